// Checks io/ShortestFloat against std::to_chars on every float of its fast range (both signs,
// 2^-24 <= |x| < 2^16: 671 M floats), in parallel, and prints the mismatches (at most 20) and
// their count; exit status 1 if any. `--binades a b`: only biased exponents a .. b.
//
//   shortest_float_check [--binades 103 142]
#include "io/ShortestFloat.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

int main(int argc, char** argv) {
    std::uint32_t lo = 103, hi = 142;
    for (int i = 1; i < argc; ++i) {
        if (std::string(argv[i]) == "--binades" && i + 2 < argc) {
            lo = std::uint32_t(std::atoi(argv[++i]));
            hi = std::uint32_t(std::atoi(argv[++i]));
        } else {
            std::fprintf(stderr, "usage: shortest_float_check [--binades LO HI]\n");
            return 2;
        }
    }
    std::atomic<std::uint64_t> checked{0}, mismatches{0}, fast{0};
    std::mutex printing;
    const std::uint64_t first = std::uint64_t(lo) << 23, last = (std::uint64_t(hi) + 1) << 23;
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(first, last, 1 << 16), [&](const auto& r) {
        std::uint64_t n = 0, bad = 0, f = 0;
        for (std::uint64_t b = r.begin(); b != r.end(); ++b)
            for (std::uint32_t sign = 0; sign < 2; ++sign) {
                const std::uint32_t bits = std::uint32_t(b) | (sign << 31);
                float x;
                std::memcpy(&x, &bits, sizeof x);
                char want[64], got[64];
                const char* wantEnd = std::to_chars(want, want + sizeof want, x).ptr;
                const char* gotEnd = aniso::writeShortestFloat(got, x);
                f += aniso::shortestFloatFastPath(x);
                ++n;
                if (std::size_t(wantEnd - want) != std::size_t(gotEnd - got) ||
                    std::memcmp(want, got, std::size_t(wantEnd - want)) != 0) {
                    if (++bad + mismatches.load() <= 20) {
                        std::lock_guard<std::mutex> lock(printing);
                        std::printf("0x%08x: std::to_chars '%.*s', writeShortestFloat '%.*s'\n", bits,
                                    int(wantEnd - want), want, int(gotEnd - got), got);
                    }
                }
            }
        checked += n, mismatches += bad, fast += f;
    });
    std::printf("%llu floats (biased exponents %u .. %u, both signs), %llu on the fast path, %llu mismatches\n",
                (unsigned long long)checked.load(), lo, hi, (unsigned long long)fast.load(),
                (unsigned long long)mismatches.load());
    return mismatches.load() ? 1 : 0;
}
