// The bytes of Blosc's blosc_compress_ctx as OpenVDB calls it for a leaf buffer (level 9, byte
// shuffle, type size 4, LZ4, one block of the whole buffer, one thread), without its cost per call.
//
// Blosc (1.21) splits the shuffled buffer into 4 streams and LZ4_compress_fast (1.9.4) compresses
// each with a fresh state: a 16 KB hash table zeroed per stream, 64 KB of memset for a leaf of 2 KB
// (in time about 0.5 % of violent_splash's one-thread run, perf; bench/vdb_budget.md).
// Here LZ4's compressor (LZ4_compress_generic for its 64 KB table type, no dictionary, limited
// output, acceleration 1) runs on one table kept across calls: each entry carries the number of
// the call that wrote it, and an entry of another call reads as a zeroed one (position 0), so
// every call finds exactly the candidates of a fresh table and writes the same bytes. Buffers
// outside the plain case (not a multiple of 4 bytes, under 512 bytes, streams over 64 KB) are
// left to Blosc itself.
// Tested byte for byte against blosc_compress_ctx (tests/vdb/test_BloscLz4.cc).
// Adapted from LZ4 1.9.4 lib/lz4.c (BSD 2-Clause, Copyright (c) 2011-2020 Yann Collet) and
// c-blosc 1.21.3 blosc/blosc.c (BSD 3-Clause, Copyright (c) 2009-2018 Francesc Alted).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace aniso::_internal {

class BloscLz4 {
public:
    /// blosc_compress_ctx(9, 1, 4, bytes, data, out, bytes + 16, "lz4", bytes, 1)'s bytes at
    /// `out` (room for bytes + 16) and its result (the size written); -1 when the buffer is not
    /// the plain case (the caller asks Blosc).
    int compress(const char* data, std::size_t bytes, char* out);

    /// Largest buffer compress() handles itself: 4 streams of 64 KB - 1.
    static constexpr std::size_t kMaxBytes = 4 * 65535;
    static constexpr std::size_t kMinBytes = 512;  ///< Blosc splits from 128 values of 4 bytes

private:
    /// LZ4_compress_fast(src, dst, size, capacity, 1) with a fresh state: the compressed size,
    /// 0 when it does not fit in `capacity`.
    int lz4Block(const std::uint8_t* src, int size, std::uint8_t* dst, int capacity);

    static constexpr int kHashLog = 13;  ///< LZ4's byU16 table: 2^(LZ4_MEMORY_USAGE - 1) entries
    std::vector<std::uint32_t> mTable = std::vector<std::uint32_t>(std::size_t(1) << kHashLog, 0u);
    std::uint32_t mCall = 0;               ///< the current call's number (1 .. 65535), high half of an entry
    std::vector<std::uint8_t> mShuffled;   ///< the shuffled buffer
};

}  // namespace aniso::_internal
