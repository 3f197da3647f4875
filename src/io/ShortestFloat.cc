#include "io/ShortestFloat.h"

#include "io/DecimalDigits.h"

#include <charconv>
#include <cstdint>
#include <cstring>

namespace aniso {

namespace {

// The fast range: biased exponents 103 .. 142, 2^-24 <= |x| < 2^16. Below it 5^S (S below)
// times the 26-bit interval bounds passes 2^64; above it (integers with zeros before the point,
// std::to_chars's own handling of large floats in fixed notation) nothing was checked.
constexpr std::uint32_t kLowestExponent = 103, kHighestExponent = 142;

constexpr std::uint64_t kPowersOf5[] = {1ull, 5ull, 25ull, 125ull, 625ull, 3125ull, 15625ull, 78125ull, 390625ull,
                                        1953125ull, 9765625ull, 48828125ull, 244140625ull, 1220703125ull,
                                        6103515625ull, 30517578125ull, 152587890625ull, 762939453125ull};

}  // namespace

bool shortestFloatFastPath(float x) {
    std::uint32_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    const std::uint32_t e = (bits >> 23) & 0xffu;
    return e >= kLowestExponent && e <= kHighestExponent;
}

char* writeShortestFloat(char* out, float x) {
    std::uint32_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    const std::uint32_t ieeeExponent = (bits >> 23) & 0xffu, ieeeMantissa = bits & 0x7fffffu;
    if (ieeeExponent < kLowestExponent || ieeeExponent > kHighestExponent)
        return std::to_chars(out, out + kShortestFloatMaxChars, x).ptr;
    if (bits >> 31) *out++ = '-';

    // x = mv 2^-F with mv = 4 m2; the floats that round to x are those in [mm, mp] 2^-F (the
    // ends included when m2 is even: round half to even), mm nearer below a power of two.
    const std::uint32_t m2 = ieeeMantissa | (1u << 23);
    const int F = 152 - int(ieeeExponent);                           // 10 .. 49
    const bool acceptBounds = (m2 & 1u) == 0;
    const std::uint64_t mv = 4ull * m2, mp = mv + 2, mm = mv - 1 - (ieeeMantissa != 0);
    // The decimal grid 10^-S, one digit finer than Ryu's first grid (q = floor(F log10 5),
    // 10^(q - F), at most a quarter of the float's spacing, so that at least three of its points
    // fall in the interval: the search below drops at least one digit, the one Ryu rounds by).
    // y 10^S = y 5^S / 2^(F - S): exact in 64 bits (5^S < 2^38, the bounds < 2^26).
    const int q = int((std::uint32_t(F) * 732923u) >> 20);
    const int S = F - q + 1, shift = q - 1;
    const std::uint64_t pow5 = kPowersOf5[S];
    const std::uint64_t lowMask = (std::uint64_t(1) << shift) - 1;
    const std::uint64_t pv = mv * pow5, pp = mp * pow5, pm = mm * pow5;
    std::uint64_t vr = pv >> shift, vp = pp >> shift, vm = pm >> shift;  // floors on the grid
    bool vrIsTrailingZeros = (pv & lowMask) == 0, vmIsTrailingZeros = (pm & lowMask) == 0;
    if (!acceptBounds && (pp & lowMask) == 0) --vp;  // the upper end excluded
    if (!acceptBounds) vmIsTrailingZeros = false;    // the lower end excluded (vr > vm then)

    // Ryu's search: drop digits while a shorter number stays within (vm, vp], then round vr
    // to nearest (half to even on an exact half).
    int removed = 0;
    std::uint32_t output;
    if (!vmIsTrailingZeros && !vrIsTrailingZeros) {  // nearly always: two digits at a time first
        bool roundUp = false;
        while (vp / 100 > vm / 100) {
            roundUp = vr % 100 >= 50;
            vr /= 100, vp /= 100, vm /= 100;
            removed += 2;
        }
        if (vp / 10 > vm / 10) {
            roundUp = vr % 10 >= 5;
            vr /= 10, vp /= 10, vm /= 10;
            ++removed;
        }
        output = std::uint32_t(vr + (vr == vm || roundUp));
    } else {
        std::uint32_t lastRemovedDigit = 0;
        while (vp / 10 > vm / 10) {
            vmIsTrailingZeros &= vm % 10 == 0;
            vrIsTrailingZeros &= lastRemovedDigit == 0;
            lastRemovedDigit = std::uint32_t(vr % 10);
            vr /= 10, vp /= 10, vm /= 10;
            ++removed;
        }
        if (vmIsTrailingZeros) {
            while (vm % 10 == 0) {
                vrIsTrailingZeros &= lastRemovedDigit == 0;
                lastRemovedDigit = std::uint32_t(vr % 10);
                vr /= 10, vp /= 10, vm /= 10;
                ++removed;
            }
        }
        if (vrIsTrailingZeros && lastRemovedDigit == 5 && vr % 2 == 0) lastRemovedDigit = 4;
        output = std::uint32_t(vr + ((vr == vm && (!acceptBounds || !vmIsTrailingZeros)) || lastRemovedDigit >= 5));
    }
    const int exponent = removed - S;  // of the last digit

    // Plain std::to_chars: fixed or scientific, whichever is shorter, fixed on a tie. The pieces
    // are moved with fixed-size copies (the room past the text takes what lies beyond them).
    char digits[32];
    const int n = decimalDigitCount(output);  // at most 10
    writeDecimalDigits(digits, output, n);
    const int E = n - 1 + exponent;  // scientific exponent
    const int fixedLength = exponent >= 0 ? n + exponent : (E >= 0 ? n + 1 : n + 1 - E);
    const int scientificLength = n + (n > 1) + 2 + (E <= -100 || E >= 100 ? 3 : 2);
    if (fixedLength <= scientificLength) {
        if (exponent >= 0) {  // digits, then zeros (n + exponent = E + 1 <= 5 here)
            std::memcpy(out, digits, 16);
            std::memset(out + n, '0', std::size_t(exponent));
            return out + n + exponent;
        }
        if (E >= 0) {  // d.ddd (E <= 4 here)
            std::memcpy(out, digits, 8);
            out[E + 1] = '.';
            std::memcpy(out + E + 2, digits + E + 1, 16);
            return out + n + 1;
        }
        std::memcpy(out, "0.000000", 8);  // 0.000ddd (at most 3 zeros here: E >= -4)
        std::memcpy(out + 1 - E, digits, 16);
        return out + n + 1 - E;
    }
    out[0] = digits[0];
    if (n > 1) {
        out[1] = '.';
        std::memcpy(out + 2, digits + 1, 16);
        out += n + 1;
    } else {
        out += 1;
    }
    *out++ = 'e';
    *out++ = E < 0 ? '-' : '+';
    const int a = E < 0 ? -E : E;
    if (a < 10) *out++ = '0';  // at least two digits, as printf's %e
    const int m = decimalDigitCount(std::uint64_t(a));
    writeDecimalDigits(out, std::uint64_t(a), m);
    return out + m;
}

}  // namespace aniso
