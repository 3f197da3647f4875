// vdb/BloscLz4.h against Blosc itself: blosc_compress_ctx(9, shuffle, 4, n, LZ4, blocksize n, 1
// thread), OpenVDB's call for a leaf buffer, byte for byte, on the kinds of buffers a .vdb's
// leaves hold (smooth level set values, fogs with runs of 0 and 1, velocities, random bits that
// do not compress), many calls on one compressor (the table reused across calls and past the
// wrap of its call numbers), and the buffers it leaves to Blosc.
#ifdef ANISO_HAVE_BLOSC
#include "vdb/BloscLz4.h"

#include <blosc.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using aniso::_internal::BloscLz4;

namespace {

std::vector<char> bloscBytes(const std::vector<char>& data) {
    std::vector<char> out(data.size() + BLOSC_MAX_OVERHEAD);
    const int n = blosc_compress_ctx(9, 1, sizeof(float), data.size(), data.data(), out.data(), out.size(),
                                     BLOSC_LZ4_COMPNAME, data.size(), 1);
    out.resize(n > 0 ? std::size_t(n) : 0);
    return out;
}

/// compress()'s bytes, or none when it leaves the buffer to Blosc.
std::vector<char> ownBytes(BloscLz4& lz4, const std::vector<char>& data) {
    std::vector<char> out(data.size() + BLOSC_MAX_OVERHEAD);
    const int n = lz4.compress(data.data(), data.size(), out.data());
    out.resize(n > 0 ? std::size_t(n) : 0);
    return out;
}

std::vector<char> floatBytes(const std::vector<float>& v) {
    std::vector<char> b(v.size() * sizeof(float));
    std::memcpy(b.data(), v.data(), b.size());
    return b;
}

/// Buffers of `count` floats of kind k (0 .. 6).
std::vector<float> buffer(int kind, std::size_t count, std::mt19937& rng) {
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<float> v(count);
    const float a = u(rng), b = u(rng), c = u(rng);
    for (std::size_t i = 0; i < count; ++i) {
        const float x = float(i % 8), y = float((i / 8) % 8), z = float(i / 64);
        switch (kind) {
            case 0: v[i] = 0.1f * (a * x + b * y + c * z) + 0.3f; break;               // a level set's plane
            case 1: v[i] = std::clamp(0.2f * (x + y - z) + a, 0.0f, 1.0f); break;        // a fog: runs of 0 and 1
            case 2: v[i] = u(rng); break;                                               // random: LZ4 cannot compress
            case 3: v[i] = a; break;                                                    // constant
            case 4: v[i] = (i % 37 == 0) ? u(rng) : 0.0f; break;                        // sparse
            case 5: v[i] = float(int(8 * std::sin(0.3f * float(i)))) * 0.125f; break;    // few values, repeating
            default: v[i] = (i < count / 2) ? u(rng) : float(i % 3); break;             // half random, half runs
        }
    }
    return v;
}

}  // namespace

TEST(BloscLz4, SameBytesAsBloscOnLeafLikeBuffers) {
    std::mt19937 rng(12);
    BloscLz4 lz4;  // one compressor for every call: its table reused
    std::size_t compared = 0, copied = 0;
    for (std::size_t count : {128, 129, 200, 384, 512, 1000, 1536, 4096, 16383}) {
        for (int kind = 0; kind < 7; ++kind)
            for (int rep = 0; rep < 6; ++rep) {
                const std::vector<char> data = floatBytes(buffer(kind, count, rng));
                const std::vector<char> own = ownBytes(lz4, data);
                ASSERT_FALSE(own.empty()) << count << " floats, kind " << kind;
                ASSERT_EQ(own, bloscBytes(data)) << count << " floats, kind " << kind << ", rep " << rep;
                ++compared;
                copied += (own[2] & 0x02) != 0;  // Blosc's flag: the buffer stored as it is
            }
    }
    EXPECT_GT(copied, 0u);  // random floats: LZ4 cannot compress them
    EXPECT_LT(copied, compared / 2);
    EXPECT_EQ(compared, 9u * 7u * 6u);
}

// Past 65,535 LZ4 calls (4 a buffer) the call numbers wrap and the table is zeroed once: the
// bytes stay Blosc's on either side (here 17,000 buffers, each compared).
TEST(BloscLz4, SameBytesPastTheWrapOfItsCallNumbers) {
    std::mt19937 rng(3);
    BloscLz4 lz4;
    for (int i = 0; i < 17000; ++i) {
        const std::vector<char> data = floatBytes(buffer(i % 7, 128 + std::size_t(i % 5) * 64, rng));
        ASSERT_EQ(ownBytes(lz4, data), bloscBytes(data)) << "buffer " << i;
    }
}

// Random bytes (not floats) and half-float-like sizes: those it takes match, the others (not a
// multiple of 4 bytes, under 512 bytes, over 4 x 64 KB) are left to Blosc.
TEST(BloscLz4, LeavesTheOtherBuffersToBlosc) {
    std::mt19937 rng(5);
    BloscLz4 lz4;
    std::vector<char> out(BloscLz4::kMaxBytes + 64 + BLOSC_MAX_OVERHEAD);
    for (std::size_t bytes : {std::size_t(0), std::size_t(4), std::size_t(508), std::size_t(514),
                              std::size_t(1022), BloscLz4::kMaxBytes + 4})
        EXPECT_EQ(lz4.compress(out.data(), bytes, out.data() + 8), -1) << bytes << " bytes";
    for (std::size_t bytes : {std::size_t(512), std::size_t(2048), BloscLz4::kMaxBytes}) {
        std::vector<char> data(bytes);
        for (char& c : data) c = char(rng() % 4 == 0 ? rng() : 7);  // compressible bytes with noise
        ASSERT_EQ(ownBytes(lz4, data), bloscBytes(data)) << bytes << " bytes";
    }
}
#endif
