// Frame tokens in file names ($F4, ####, %04d) and frame lists (1-240x2,300).
#include "cache/FramePattern.h"

#include "core/Errors.h"

#include <cctype>
#include <cstdint>
#include <limits>
#include <unordered_set>

namespace aniso {

namespace {

/// Largest frame list parseFrameRange builds (a typo like 1-1000000000 must not eat the RAM).
constexpr std::uint64_t kMaxFrames = 10'000'000;

bool isIdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

/// If a frame token starts at `s[i]`, returns its length and sets `width`; else 0.
/// `$F` must not run into a longer Houdini variable ($FPS, $FSTART, $FEND stay literal).
std::size_t tokenAt(const std::string& s, std::size_t i, int& width) {
    const std::size_t n = s.size();
    if (s[i] == '$' && i + 1 < n && s[i + 1] == 'F') {
        std::size_t len = 2;
        width = 1;
        if (i + 2 < n && s[i + 2] >= '1' && s[i + 2] <= '9') {
            width = s[i + 2] - '0';
            len = 3;
        }
        // Like Houdini, the variable name runs on: `$FPS`, `$F45`, `$F4x` are other variables.
        if (i + len < n && isIdentChar(s[i + len])) return 0;
        return len;
    }
    if (s[i] == '#') {
        std::size_t len = 0;
        while (i + len < n && s[i + len] == '#') ++len;
        width = static_cast<int>(len);
        return len;
    }
    if (s[i] == '%') {
        // %d or %0<N>d (N = 1..2 digits)
        std::size_t j = i + 1;
        width = 1;
        if (j < n && s[j] == '0') {
            ++j;
            std::size_t start = j;
            while (j < n && std::isdigit(static_cast<unsigned char>(s[j])) && j - start < 2) ++j;
            if (j == start) return 0;
            width = std::stoi(s.substr(start, j - start));
        }
        if (j < n && s[j] == 'd') return j + 1 - i;
        return 0;
    }
    return 0;
}

std::string formatFrame(std::int64_t frame, int width) {
    // Magnitude as unsigned: -INT64_MIN does not fit in int64.
    const std::uint64_t magnitude = frame < 0 ? 0 - static_cast<std::uint64_t>(frame) : static_cast<std::uint64_t>(frame);
    // printf's %0Nd: the width counts the sign, so -12 in 4 is "-012" (as Houdini's padzero).
    std::string digits = std::to_string(magnitude);
    const int digitWidth = frame < 0 ? width - 1 : width;
    if (static_cast<int>(digits.size()) < digitWidth)
        digits.insert(0, static_cast<std::size_t>(digitWidth) - digits.size(), '0');
    return frame < 0 ? "-" + digits : digits;
}

[[noreturn]] void badRange(const std::string& text, const std::string& problem) {
    throw UsageError("bad frame range '" + text + "': " + problem +
                     " (expected e.g. 12, 1-240, 1-240x2, 1-10,20,30-40)");
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string::npos) return {};
    return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

/// Parses a (possibly negative) integer at s[pos], advancing pos. False when there is none.
bool parseInt(const std::string& s, std::size_t& pos, std::int64_t& out, const std::string& text) {
    std::size_t i = pos;
    bool negative = false;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) negative = s[i++] == '-';
    const std::size_t start = i;
    std::uint64_t v = 0;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
        if (v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) / 100)
            badRange(text, "number too large");
        v = v * 10 + static_cast<std::uint64_t>(s[i] - '0');
        ++i;
    }
    if (i == start) return false;
    out = negative ? -static_cast<std::int64_t>(v) : static_cast<std::int64_t>(v);
    pos = i;
    return true;
}

}  // namespace

bool hasFramePattern(const std::string& path) {
    int width = 0;
    for (std::size_t i = 0; i < path.size(); ++i)
        if (tokenAt(path, i, width)) return true;
    return false;
}

std::string expandFramePattern(const std::string& pattern, std::int64_t frame) {
    std::string out;
    out.reserve(pattern.size() + 8);
    for (std::size_t i = 0; i < pattern.size();) {
        int width = 0;
        if (const std::size_t len = tokenAt(pattern, i, width)) {
            out += formatFrame(frame, width);
            i += len;
        } else {
            out += pattern[i++];
        }
    }
    return out;
}

std::vector<std::int64_t> parseFrameRange(const std::string& text) {
    std::vector<std::int64_t> frames;
    std::unordered_set<std::int64_t> seen;
    if (trim(text).empty()) badRange(text, "empty");
    std::size_t itemStart = 0;
    while (itemStart <= text.size()) {
        std::size_t comma = text.find(',', itemStart);
        if (comma == std::string::npos) comma = text.size();
        const std::string item = trim(text.substr(itemStart, comma - itemStart));
        itemStart = comma + 1;
        if (item.empty()) badRange(text, "empty item");

        std::size_t pos = 0;
        std::int64_t first = 0, last = 0, step = 1;
        if (!parseInt(item, pos, first, text)) badRange(text, "'" + item + "' is not a frame number");
        last = first;
        if (pos < item.size() && item[pos] == '-') {
            ++pos;
            if (!parseInt(item, pos, last, text)) badRange(text, "'" + item + "' has no end frame after '-'");
            if (pos < item.size() && item[pos] == 'x') {
                ++pos;
                if (!parseInt(item, pos, step, text)) badRange(text, "'" + item + "' has no step after 'x'");
                if (step < 1) badRange(text, "step must be at least 1 in '" + item + "'");
            }
            if (last < first) badRange(text, "end before start in '" + item + "'");
        }
        if (pos != item.size()) badRange(text, "unexpected '" + item.substr(pos) + "' in '" + item + "'");

        const std::uint64_t count =
            (static_cast<std::uint64_t>(last) - static_cast<std::uint64_t>(first)) / static_cast<std::uint64_t>(step) + 1;
        if (count > kMaxFrames || frames.size() + count > kMaxFrames)
            badRange(text, "more than " + std::to_string(kMaxFrames) + " frames");
        for (std::uint64_t k = 0; k < count; ++k) {
            const std::int64_t f = first + static_cast<std::int64_t>(k) * step;
            if (seen.insert(f).second) frames.push_back(f);
        }
    }
    return frames;
}

}  // namespace aniso
