// ShortestFloat.cc and DecimalDigits.h: the bytes of std::to_chars, text that reads back exactly.
// (Every float of the fast range is compared by tools/mesh_bench/shortest_float_check; here a
// sample of every binade, both signs, the fast range's edges and the fallbacks.)
#include "io/DecimalDigits.h"
#include "io/ShortestFloat.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace aniso {
namespace {

float fromBits(std::uint32_t bits) {
    float x;
    std::memcpy(&x, &bits, sizeof x);
    return x;
}

/// Floats of every biased exponent 0 .. 255 and both signs: the mantissas 0, 1, 2, the largest
/// two, and `perBinade` pseudo-random ones (a fixed-seed LCG).
std::vector<float> samples(int perBinade) {
    std::vector<float> out;
    std::uint64_t state = 0x9e3779b97f4a7c15ull;
    for (std::uint32_t e = 0; e < 256; ++e)
        for (std::uint32_t sign = 0; sign < 2; ++sign) {
            std::vector<std::uint32_t> mantissas = {0u, 1u, 2u, 0x7ffffeu, 0x7fffffu};
            for (int i = 0; i < perBinade; ++i) {
                state = state * 6364136223846793005ull + 1442695040888963407ull;
                mantissas.push_back(std::uint32_t(state >> 41) & 0x7fffffu);
            }
            for (const std::uint32_t m : mantissas) out.push_back(fromBits((sign << 31) | (e << 23) | m));
        }
    return out;
}

std::string shortest(float x) {
    char text[64];
    std::memset(text, '#', sizeof text);
    const char* end = writeShortestFloat(text, x);
    EXPECT_LE(end - text, kShortestFloatMaxChars);
    for (int i = kShortestFloatRoom; i < int(sizeof text); ++i) EXPECT_EQ(text[i], '#') << "wrote past its room";
    return std::string(static_cast<const char*>(text), end);
}

std::string reference(float x) {
    char text[64];
    const char* end = std::to_chars(text, text + sizeof text, x).ptr;
    return std::string(static_cast<const char*>(text), end);
}

TEST(ShortestFloat, SameBytesAsToCharsOnEveryBinade) {
    int fast = 0, mismatches = 0;
    for (const float x : samples(2000)) {
        fast += shortestFloatFastPath(x);
        const std::string got = shortest(x), want = reference(x);
        if (got != want && ++mismatches <= 10) ADD_FAILURE() << "float " << want << ": wrote " << got;
    }
    EXPECT_EQ(mismatches, 0);
    EXPECT_EQ(fast, 40 * 2 * 2005);  // biased exponents 103 .. 142 on the fast path
}

TEST(ShortestFloat, ReadsBackAsTheSameFloat) {
    for (const float x : samples(500)) {
        if (!std::isfinite(x)) continue;
        const std::string text = shortest(x);
        float back = std::numeric_limits<float>::quiet_NaN();
        const auto result = std::from_chars(text.data(), text.data() + text.size(), back);
        ASSERT_EQ(result.ec, std::errc()) << text;
        ASSERT_EQ(result.ptr, text.data() + text.size()) << text;
        ASSERT_EQ(std::memcmp(&back, &x, sizeof x), 0) << text;
    }
}

TEST(ShortestFloat, FastRangeEdgesAndHalfwayCases) {
    // The fast range's first and last floats and their neighbours outside it, powers of two
    // (a narrower interval below), and floats whose shortest text is a round half.
    for (const std::uint32_t bits : {0x33800000u, 0x337fffffu, 0x477fffffu, 0x47800000u, 0x3f800000u, 0x3f7fffffu,
                                     0x3c000016u, 0x3c000033u, 0x00000000u, 0x80000000u, 0x7f800000u})
        EXPECT_EQ(shortest(fromBits(bits)), reference(fromBits(bits))) << std::hex << bits;
    EXPECT_TRUE(shortestFloatFastPath(1.0f));
    EXPECT_TRUE(shortestFloatFastPath(-0.001f));
    EXPECT_FALSE(shortestFloatFastPath(1e-9f));
    EXPECT_FALSE(shortestFloatFastPath(1e6f));
    EXPECT_EQ(shortest(0.1f), "0.1");
    EXPECT_EQ(shortest(-1.5e-5f), "-1.5e-05");
    EXPECT_EQ(shortest(10000.0f), "10000");
}

TEST(DecimalDigits, SameAsToCharsForEveryLength) {
    std::vector<std::uint64_t> values = {0, 1, 9, std::numeric_limits<std::uint64_t>::max()};
    std::uint64_t p = 1;
    for (int k = 1; k < 20; ++k) {
        p *= 10;
        for (const std::uint64_t v : {p - 1, p, p + 1, p + p / 3, 2 * p - 1}) values.push_back(v);
    }
    for (const std::uint64_t v : values) {
        char want[32], got[32];
        const std::size_t n = std::size_t(std::to_chars(want, want + sizeof want, v).ptr - want);
        ASSERT_EQ(decimalDigitCount(v), int(n)) << v;
        writeDecimalDigits(got, v, int(n));
        EXPECT_EQ(std::string(got, n), std::string(want, n));
    }
}

TEST(DecimalDigits, ZeroPaddedEightDigits) {
    std::uint32_t state = 7;
    for (int i = 0; i < 20000; ++i) {
        state = state * 1664525u + 1013904223u;
        const std::uint32_t v = i < 10000 ? std::uint32_t(i) * 9999u % 100000000u : state % 100000000u;
        char want[16], got[16];
        std::snprintf(want, sizeof want, "%08u", v);
        for (int n = 1; n <= 8; ++n) {
            writeZeroPaddedDigits8(got, v, n);
            ASSERT_EQ(std::string(got, std::size_t(n)), std::string(want + 8 - n, std::size_t(n))) << v << " " << n;
        }
    }
}

}  // namespace
}  // namespace aniso
