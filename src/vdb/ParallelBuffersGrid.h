// A grid that OpenVDB's Archive writes with its leaf buffers serialised in parallel.
//
// Archive::writeGrid calls the grid's virtual writeBuffers(os), which writes every leaf's
// value mask and (compressed) values one after another, in tree order, on one thread: Blosc or
// Zip per 8^3 leaf, half of a .vdb's writing time. Here blocks of leaves are serialised into
// memory in parallel, each with a copy of the stream's OpenVDB state (compression flags, grid
// background, half floats: copyfmt copies the iword/pword slots where io:: keeps them), and
// the blocks are written in order: the same bytes as GridT::writeBuffers (tested). Without Zip
// a block's leaves are appended to a byte vector by vdb/LeafBufferBytes.h (the same bytes
// without a stream and an allocation per value array); with Zip each leaf is OpenVDB's.
// Included only by VdbWriter.cc (OpenVDB headers are slow to compile).
#pragma once

#include "vdb/LeafBufferBytes.h"

#include <openvdb/io/io.h>
#include <openvdb/openvdb.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#include <cstring>
#include <ostream>
#include <streambuf>
#include <vector>

namespace aniso::_internal {

/// An in-memory output stream buffer, seekable (OpenVDB writes a .vdb's grid offsets by
/// seeking back).
class ByteBuffer : public std::streambuf {
public:
    std::vector<char>& bytes() { return mBytes; }

protected:
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        const std::size_t end = mPos + std::size_t(n);
        if (end > mBytes.size()) mBytes.resize(end);
        std::memcpy(mBytes.data() + mPos, s, std::size_t(n));
        mPos = end;
        return n;
    }
    int_type overflow(int_type c) override {
        if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
        const char ch = traits_type::to_char_type(c);
        xsputn(&ch, 1);
        return c;
    }
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? off_type(mPos)
                                                                                        : off_type(mBytes.size());
        if (base + off < 0 || base + off > off_type(mBytes.size())) return pos_type(off_type(-1));
        mPos = std::size_t(base + off);
        return pos_type(off_type(mPos));
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        return seekoff(off_type(pos), std::ios_base::beg, which);
    }

private:
    std::vector<char> mBytes;
    std::size_t mPos = 0;
};

template <typename GridT>
class ParallelBuffersGrid final : public GridT {
public:
    /// Shares `grid`'s tree; copies its metadata and transform.
    explicit ParallelBuffersGrid(GridT& grid) : GridT(grid, openvdb::ShallowCopy()) {}

    void writeBuffers(std::ostream& os) const override {
        constexpr std::size_t kLeavesPerBlock = 512;
        openvdb::tree::LeafManager<const typename GridT::TreeType> leaves(this->tree());
        const std::size_t count = leaves.leafCount();
        // Blocks go to `os` a group at a time: at most kBlocksPerGroup blocks' bytes (8,192
        // leaves, <= 16 MiB uncompressed floats) in memory, not the whole grid's.
        constexpr std::size_t kBlocksPerGroup = 16;
        const std::size_t blockCount = (count + kLeavesPerBlock - 1) / kLeavesPerBlock;
        const bool half = this->saveFloatAsHalf();
        const std::uint32_t compression = openvdb::io::getDataCompression(os);
        const bool ownBytes = leafBufferBytesHandle(compression);
        const auto& background = this->tree().background();  // the stream's (RootNode::writeTopology)
        for (std::size_t first = 0; first < blockCount; first += kBlocksPerGroup) {
            std::vector<ByteBuffer> blocks(std::min(kBlocksPerGroup, blockCount - first));
            tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t k) {
                const std::size_t b = first + k;
                const std::size_t begin = b * kLeavesPerBlock, end = std::min(count, begin + kLeavesPerBlock);
                if (ownBytes) {
                    std::vector<char>& bytes = blocks[k].bytes();
                    bytes.reserve((end - begin) * (sizeof(typename GridT::ValueType) * 512 / 2 + 128));
                    LeafBufferScratch scratch;
                    for (std::size_t i = begin; i < end; ++i)
                        appendLeafBuffers(bytes, leaves.leaf(i), background, compression, half, scratch);
                    return;
                }
                std::ostream local(&blocks[k]);
                local.copyfmt(os);  // OpenVDB's per-stream state
                local.exceptions(std::ios_base::goodbit);
                for (std::size_t i = begin; i < end; ++i) leaves.leaf(i).writeBuffers(local, half);
            });
            for (ByteBuffer& block : blocks) os.write(block.bytes().data(), std::streamsize(block.bytes().size()));
        }
    }
};

}  // namespace aniso::_internal
