// The bytes OpenVDB's LeafNode::writeBuffers writes for one leaf, appended to a byte vector.
//
// LeafNode::writeBuffers (OpenVDB 10) is the value mask, then io::writeCompressedValues: a
// metadata byte (io::MaskCompress's choice), at most two inactive values, a selection mask, and
// the (active) values through io::writeData, which for Blosc calls io::bloscToStream. Each of
// those goes through std::ostream::write (a sentry, a virtual xsputn) into a growing buffer, and
// bloscToStream and writeCompressedValues allocate a buffer per call: on violent_splash that
// stream and allocation overhead was as large as LZ4's own work (bench/vdb_write.md). Here the
// same bytes are appended to a std::vector<char> with the leaf's scratch arrays reused, and Blosc
// is called as bloscToStream calls it (blosc_compress_ctx, level 9, byte shuffle, type size 4,
// LZ4, one block, one thread). Zip is not handled (the caller keeps OpenVDB's path for it).
// Tested byte for byte against LeafNode::writeBuffers for every mask-compression case, with and
// without half floats (tests/vdb/test_LeafBufferBytes.cc).
// Included only by VdbWriter.cc (through ParallelBuffersGrid.h) and its test.
#pragma once

#include <openvdb/io/Compression.h>
#include <openvdb/openvdb.h>

#ifdef ANISO_HAVE_BLOSC
#include <blosc.h>
#endif

#include <cstdint>
#include <cstring>
#include <vector>

namespace aniso::_internal {

/// Whether appendLeafBuffers writes the bytes of a stream with these io::COMPRESS_* flags (Zip: no).
/// Without Blosc (an OpenVDB built without it) only uncompressed buffers.
inline bool leafBufferBytesHandle(std::uint32_t compression) {
#ifdef ANISO_HAVE_BLOSC
    return (compression & openvdb::io::COMPRESS_ZIP) == 0;
#else
    return (compression & (openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_BLOSC)) == 0;
#endif
}

/// One thread's reused arrays (the gathered values, their half floats, Blosc's output).
struct LeafBufferScratch {
    std::vector<char> values, half, compressed;
};

inline void appendBytes(std::vector<char>& out, const void* data, std::size_t size) {
    const std::size_t at = out.size();
    out.resize(at + size);
    if (size) std::memcpy(out.data() + at, data, size);
}

template <typename MaskT>
void appendMask(std::vector<char>& out, const MaskT& mask) {
    for (openvdb::Index w = 0; w < MaskT::WORD_COUNT; ++w) {
        const typename MaskT::Word word = mask.template getWord<typename MaskT::Word>(w);
        appendBytes(out, &word, sizeof word);
    }
}

/// io::writeData(os, data, count, compression) for Blosc or no compression: bloscToStream's
/// int64 size (negative when stored raw) and bytes, or the raw bytes.
inline void appendData(std::vector<char>& out, const char* data, std::size_t bytes, std::uint32_t compression,
                       LeafBufferScratch& scratch) {
    if (!(compression & openvdb::io::COMPRESS_BLOSC)) {
        appendBytes(out, data, bytes);
        return;
    }
#ifdef ANISO_HAVE_BLOSC
    int outBytes = int(bytes) + BLOSC_MAX_OVERHEAD;
    if (scratch.compressed.size() < std::size_t(outBytes)) scratch.compressed.resize(std::size_t(outBytes));
    outBytes = blosc_compress_ctx(/*clevel=*/9, /*doshuffle=*/true, /*typesize=*/sizeof(float), bytes, data,
                                  scratch.compressed.data(), std::size_t(outBytes), BLOSC_LZ4_COMPNAME,
                                  /*blocksize=*/bytes, /*numthreads=*/1);
    if (outBytes <= 0) {
        const std::int64_t negBytes = -std::int64_t(bytes);
        appendBytes(out, &negBytes, 8);
        appendBytes(out, data, bytes);
    } else {
        const std::int64_t numBytes = outBytes;
        appendBytes(out, &numBytes, 8);
        appendBytes(out, scratch.compressed.data(), std::size_t(outBytes));
    }
#endif
}

/// Appends to `out` the bytes of leaf.writeBuffers(os, toHalf) on a stream whose data compression
/// is `compression` (leafBufferBytesHandle) and whose grid background is `background`.
template <typename LeafT>
void appendLeafBuffers(std::vector<char>& out, const LeafT& leaf, const typename LeafT::ValueType& background,
                       std::uint32_t compression, bool toHalf, LeafBufferScratch& scratch) {
    using namespace openvdb;
    using ValueT = typename LeafT::ValueType;
    using MaskT = typename LeafT::NodeMaskType;
    using HalfT = typename io::RealToHalf<ValueT>::HalfT;
    toHalf = toHalf && io::RealToHalf<ValueT>::isReal;
    const MaskT& valueMask = leaf.getValueMask();
    const ValueT* src = leaf.buffer().data();
    constexpr Index kCount = LeafT::SIZE;
    appendMask(out, valueMask);

    const ValueT* values = src;
    Index count = kCount;
    std::int8_t metadata = io::NO_MASK_AND_ALL_VALS;
    if (!(compression & io::COMPRESS_ACTIVE_MASK)) {
        appendBytes(out, &metadata, 1);
    } else {
        const io::MaskCompress<ValueT, MaskT> maskCompress(valueMask, MaskT(), src, background);
        metadata = maskCompress.metadata;
        appendBytes(out, &metadata, 1);
        if (metadata == io::NO_MASK_AND_ONE_INACTIVE_VAL || metadata == io::MASK_AND_ONE_INACTIVE_VAL ||
            metadata == io::MASK_AND_TWO_INACTIVE_VALS) {
            const int inactiveCount = metadata == io::MASK_AND_TWO_INACTIVE_VALS ? 2 : 1;
            for (int k = 0; k < inactiveCount; ++k) {
                const ValueT value = toHalf ? static_cast<ValueT>(io::truncateRealToHalf(maskCompress.inactiveVal[k]))
                                            : maskCompress.inactiveVal[k];
                appendBytes(out, &value, sizeof(ValueT));
            }
        }
        if (metadata != io::NO_MASK_AND_ALL_VALS) {
            scratch.values.resize(kCount * sizeof(ValueT));
            ValueT* gathered = reinterpret_cast<ValueT*>(scratch.values.data());
            count = 0;
            if (metadata == io::NO_MASK_OR_INACTIVE_VALS || metadata == io::NO_MASK_AND_MINUS_BG ||
                metadata == io::NO_MASK_AND_ONE_INACTIVE_VAL) {
                for (auto it = valueMask.beginOn(); it; ++it) gathered[count++] = src[it.pos()];
            } else {
                MaskT selection;
                for (Index i = 0; i < kCount; ++i) {
                    if (valueMask.isOn(i)) gathered[count++] = src[i];
                    else if (io::MaskCompress<ValueT, MaskT>::eq(src[i], maskCompress.inactiveVal[1]))
                        selection.setOn(i);
                }
                appendMask(out, selection);
            }
            values = gathered;
        }
    }
    if (!toHalf) {
        appendData(out, reinterpret_cast<const char*>(values), sizeof(ValueT) * count, compression, scratch);
        return;
    }
    if (count < 1) return;  // HalfWriter writes nothing, not even a size, for no values
    scratch.half.resize(sizeof(HalfT) * count);
    HalfT* half = reinterpret_cast<HalfT*>(scratch.half.data());
    for (Index i = 0; i < count; ++i) half[i] = io::RealToHalf<ValueT>::convert(values[i]);
    appendData(out, scratch.half.data(), sizeof(HalfT) * count, compression, scratch);
}

}  // namespace aniso::_internal
