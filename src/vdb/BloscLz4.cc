#include "vdb/BloscLz4.h"

#include <algorithm>
#include <cstring>

namespace aniso::_internal {

namespace {

constexpr int kMinMatch = 4, kLastLiterals = 5, kMfLimit = 12, kMinLength = kMfLimit + 1;
constexpr unsigned kMlBits = 4, kMlMask = (1u << kMlBits) - 1, kRunMask = (1u << (8 - kMlBits)) - 1;
constexpr int kSkipTrigger = 6;

std::uint32_t read32(const std::uint8_t* p) {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

/// LZ4_hash4 for the byU16 table.
std::uint32_t hashOf(const std::uint8_t* p) { return (read32(p) * 2654435761u) >> (32 - 13); }

/// LZ4_count: how many bytes from `in` equal those from `match`, up to `inLimit`.
unsigned countEqual(const std::uint8_t* in, const std::uint8_t* match, const std::uint8_t* inLimit) {
    const std::uint8_t* const start = in;
    while (in + 8 <= inLimit) {
        std::uint64_t a, b;
        std::memcpy(&a, in, 8);
        std::memcpy(&b, match, 8);
        if (a != b) return unsigned(in - start) + unsigned(__builtin_ctzll(a ^ b) >> 3);
        in += 8;
        match += 8;
    }
    while (in < inLimit && *in == *match) ++in, ++match;
    return unsigned(in - start);
}

std::uint8_t* putLength(std::uint8_t* op, std::size_t length) {  // the 255s and the rest
    for (; length >= 255; length -= 255) *op++ = 255;
    *op++ = std::uint8_t(length);
    return op;
}

void put32(std::uint8_t* p, std::uint32_t v) { std::memcpy(p, &v, 4); }

}  // namespace

int BloscLz4::lz4Block(const std::uint8_t* const src, const int size, std::uint8_t* const dst, const int capacity) {
    if (++mCall > 0xffffu) {  // the numbers wrapped: zero the table, as LZ4 does every call
        std::fill(mTable.begin(), mTable.end(), 0u);
        mCall = 1;
    }
    const std::uint32_t call = mCall << 16;
    std::uint32_t* const table = mTable.data();
    // An entry of an earlier call is a fresh table's zero: position 0.
    const auto get = [table, call](std::uint32_t h) -> std::uint32_t {
        const std::uint32_t e = table[h];
        return (e & 0xffff0000u) == call ? (e & 0xffffu) : 0u;
    };
    const auto put = [table, call](std::uint32_t h, std::uint32_t index) { table[h] = call | index; };

    const std::uint8_t* ip = src;
    const std::uint8_t* anchor = src;
    const std::uint8_t* const iend = src + size;
    const std::uint8_t* const mflimitPlusOne = iend - kMfLimit + 1;
    const std::uint8_t* const matchlimit = iend - kLastLiterals;
    std::uint8_t* op = dst;
    std::uint8_t* const olimit = dst + capacity;

    if (size >= kMinLength) {
        put(hashOf(ip), 0);
        ++ip;
        std::uint32_t forwardH = hashOf(ip);
        for (;;) {
            const std::uint8_t* match;
            std::uint8_t* token;
            {  // find a match
                const std::uint8_t* forwardIp = ip;
                int step = 1, searchMatchNb = 1 << kSkipTrigger;
                for (;;) {
                    const std::uint32_t h = forwardH;
                    const std::uint32_t current = std::uint32_t(forwardIp - src);
                    const std::uint32_t matchIndex = get(h);
                    ip = forwardIp;
                    forwardIp += step;
                    step = searchMatchNb++ >> kSkipTrigger;
                    if (forwardIp > mflimitPlusOne) goto lastLiterals;
                    match = src + matchIndex;
                    forwardH = hashOf(forwardIp);
                    put(h, current);
                    if (read32(match) == read32(ip)) break;
                }
            }
            while (ip > anchor && match > src && ip[-1] == match[-1]) --ip, --match;  // catch up
            {  // the literals
                const unsigned litLength = unsigned(ip - anchor);
                token = op++;
                if (op + litLength + (2 + 1 + kLastLiterals) + (litLength / 255) > olimit) return 0;
                if (litLength >= kRunMask) {
                    *token = std::uint8_t(kRunMask << kMlBits);
                    op = putLength(op, litLength - kRunMask);
                } else {
                    *token = std::uint8_t(litLength << kMlBits);
                }
                // LZ4_wildCopy8: 8 bytes at a time, up to 7 past the literals (within the input,
                // which goes on for at least MFLIMIT bytes, and within the room checked above).
                const std::uint8_t* from = anchor;
                for (std::uint8_t *to = op, *const end = op + litLength; to < end; to += 8, from += 8)
                    std::memcpy(to, from, 8);
                op += litLength;
            }
            for (;;) {  // _next_match: the offset, the match length
                const std::uint16_t offset = std::uint16_t(ip - match);
                std::memcpy(op, &offset, 2);  // little-endian
                op += 2;
                unsigned matchCode = countEqual(ip + kMinMatch, match + kMinMatch, matchlimit);
                ip += matchCode + kMinMatch;
                if (op + (1 + kLastLiterals) + (matchCode + 240) / 255 > olimit) return 0;
                if (matchCode >= kMlMask) {
                    *token = std::uint8_t(*token + kMlMask);
                    op = putLength(op, matchCode - kMlMask);
                } else {
                    *token = std::uint8_t(*token + matchCode);
                }
                anchor = ip;
                if (ip >= mflimitPlusOne) goto lastLiterals;
                put(hashOf(ip - 2), std::uint32_t(ip - 2 - src));
                const std::uint32_t h = hashOf(ip);
                const std::uint32_t current = std::uint32_t(ip - src);
                match = src + get(h);
                put(h, current);
                if (read32(match) != read32(ip)) break;
                token = op++;  // a match right away: no literals
                *token = 0;
            }
            forwardH = hashOf(++ip);
        }
    }
lastLiterals:
    const std::size_t lastRun = std::size_t(iend - anchor);
    if (op + lastRun + 1 + ((lastRun + 255 - kRunMask) / 255) > olimit) return 0;
    if (lastRun >= kRunMask) {
        *op++ = std::uint8_t(kRunMask << kMlBits);
        op = putLength(op, lastRun - kRunMask);
    } else {
        *op++ = std::uint8_t(lastRun << kMlBits);
    }
    std::memcpy(op, anchor, lastRun);
    op += lastRun;
    return int(op - dst);
}

int BloscLz4::compress(const char* data, std::size_t bytes, char* out) {
    constexpr int kTypeSize = 4, kHeader = 16;
    if (bytes % kTypeSize != 0 || bytes < kMinBytes || bytes > kMaxBytes) return -1;
    const int n = int(bytes), stream = n / kTypeSize, maxBytes = n + kHeader;
    // The byte shuffle: byte j of every value, j = 0 .. 3, one stream each.
    mShuffled.resize(bytes);
    std::uint8_t* const s0 = mShuffled.data();
    std::uint8_t* const s1 = s0 + stream;
    std::uint8_t* const s2 = s1 + stream;
    std::uint8_t* const s3 = s2 + stream;
    for (int i = 0; i < stream; ++i) {  // little-endian: byte j of value i is bits 8j .. 8j + 7
        std::uint32_t v;
        std::memcpy(&v, data + std::size_t(kTypeSize) * std::size_t(i), 4);
        s0[i] = std::uint8_t(v);
        s1[i] = std::uint8_t(v >> 8);
        s2[i] = std::uint8_t(v >> 16);
        s3[i] = std::uint8_t(v >> 24);
    }
    std::uint8_t* const dest = reinterpret_cast<std::uint8_t*>(out);
    // The header: format 2, LZ4 format 1, flags (byte shuffle, split, LZ4 = 1 << 5), type size,
    // sizes; then the one block's start, then each stream's size and bytes (blosc_c).
    dest[0] = 2;
    dest[1] = 1;
    dest[2] = 0x01 | (1 << 5);
    dest[3] = kTypeSize;
    put32(dest + 4, std::uint32_t(n));
    put32(dest + 8, std::uint32_t(n));
    int ntbytes = kHeader + 4;
    put32(dest + 16, std::uint32_t(ntbytes));
    // Blosc's last resort when the streams do not fit: flagged as copied, the buffer as it is.
    const auto copied = [&] {
        dest[2] |= 0x02;
        std::memcpy(dest + kHeader, data, bytes);
        put32(dest + 12, std::uint32_t(maxBytes));
        return maxBytes;
    };
    for (int j = 0; j < kTypeSize; ++j) {
        ntbytes += 4;
        int maxout = stream;
        if (ntbytes + maxout > maxBytes) {
            maxout = maxBytes - ntbytes;
            if (maxout <= 0) return copied();
        }
        std::uint8_t* const at = dest + ntbytes;
        int cbytes = lz4Block(mShuffled.data() + std::size_t(j) * stream, stream, at, maxout);
        if (cbytes == 0 || cbytes == stream) {  // stored raw
            if (ntbytes + stream > maxBytes) return copied();
            std::memcpy(at, mShuffled.data() + std::size_t(j) * stream, std::size_t(stream));
            cbytes = stream;
        }
        put32(at - 4, std::uint32_t(cbytes));
        ntbytes += cbytes;
    }
    put32(dest + 12, std::uint32_t(ntbytes));
    return ntbytes;
}

}  // namespace aniso::_internal
