// OpenVDB's Archive::write for a seekable stream, with each leaf buffer compressed once.
//
// Archive::writeGrid (OpenVDB 10) first fills a grid's DelayedLoadMetadata with the compressed
// size of every leaf buffer, compressing each buffer to measure it, then writes the buffers,
// compressing each again: on the default frame Blosc was 15 % of a `--vdb --obj` run's
// instructions, half of it measuring sizes (bench/vdb_write.md). That metadata only speeds up
// OpenVDB's delayed loading (removed in OpenVDB 11, whose reader drops it); without it the
// buffers are still found by their own size prefixes. This writer is Archive::write and
// writeGrid (seekable, OpenVDB 10.0.1) with that pass left out: the same file otherwise (header,
// file metadata, grid descriptors and offsets, per-grid compression, grid statistics metadata,
// transform, topology, buffers). Grids sharing a tree are left to Archive::write (instances).
// Included only by VdbWriter.cc (OpenVDB headers are slow to compile).
#pragma once

#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>
#include <openvdb/openvdb.h>

#include <cstdint>
#include <map>
#include <ostream>
#include <set>
#include <string>

namespace aniso::_internal {

class SinglePassArchive : public openvdb::io::Archive {
public:
    /// The whole file into `os` (seekable: the grids' offsets are written by seeking back).
    void writeTo(std::ostream& os, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& fileMeta) const {
        using namespace openvdb;
        std::set<const TreeBase*> trees;
        for (const GridBase::Ptr& grid : grids)
            if (grid && !trees.insert(&grid->baseTree()).second) {  // instancing: OpenVDB's own writer
                Archive::write(os, grids, /*seekable=*/true, fileMeta);
                return;
            }
        SharedPtr<io::StreamMetadata> streamMetadata = io::getStreamMetadataPtr(os);
        if (!streamMetadata) {
            streamMetadata.reset(new io::StreamMetadata);
            io::setStreamMetadataPtr(os, streamMetadata, /*transfer=*/false);
        }
        io::setDataCompression(os, compression());
        io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
        writeHeader(os, /*seekable=*/true);
        fileMeta.writeMeta(os);
        std::int32_t gridCount = 0;
        for (const GridBase::Ptr& grid : grids)
            if (grid) ++gridCount;
        os.write(reinterpret_cast<const char*>(&gridCount), sizeof(std::int32_t));
        // Unique names as Archive::write gives them (a suffix for repeated or empty names).
        std::map<std::string, int> nameCount;
        for (const GridBase::Ptr& grid : grids)
            if (grid) ++nameCount[grid->getName()];
        std::set<std::string> uniqueNames;
        for (const GridBase::Ptr& grid : grids) {
            if (grid) {
                std::string name = grid->getName();
                if (name.empty() || nameCount[name] > 1) name = io::GridDescriptor::addSuffix(name, 0);
                for (int n = 1; uniqueNames.count(name); ++n) name = io::GridDescriptor::addSuffix(grid->getName(), n);
                uniqueNames.insert(name);
                io::GridDescriptor gd(name, grid->type(), grid->saveFloatAsHalf());
                writeGridOnce(gd, grid, os, streamMetadata);
            }
            io::setDataCompression(os, compression());  // mask compression is set per grid
        }
    }

private:
    /// Archive::writeGrid (seekable) without populateDelayedLoadMetadata; `fileStreamMetadata`
    /// is the stream's metadata of the file, put back afterwards (also on an exception).
    void writeGridOnce(openvdb::io::GridDescriptor& gd, const openvdb::GridBase::ConstPtr& grid, std::ostream& os,
                       openvdb::SharedPtr<openvdb::io::StreamMetadata>& fileStreamMetadata) const {
        using namespace openvdb;
        struct Restore {
            std::ostream& os;
            SharedPtr<io::StreamMetadata>& meta;
            ~Restore() { io::setStreamMetadataPtr(os, meta, /*transfer=*/false); }
        } restore{os, fileStreamMetadata};
        SharedPtr<io::StreamMetadata> gridStreamMetadata(new io::StreamMetadata(*fileStreamMetadata));
        gridStreamMetadata->setHalfFloat(grid->saveFloatAsHalf());
        gridStreamMetadata->gridMetadata() = static_cast<const MetaMap&>(*grid);
        io::setStreamMetadataPtr(os, gridStreamMetadata, /*transfer=*/false);

        gd.writeHeader(os);
        const std::int64_t offsetPos = std::int64_t(os.tellp());
        gd.writeStreamPos(os);  // placeholders until the offsets are known
        gd.setGridPos(os.tellp());
        setGridCompression(os, *grid);

        const GridBase::ConstPtr copyOfGrid = grid->copyGrid();  // shallow: the metadata is the file's
        const GridBase::Ptr metadataOf = ConstPtrCast<GridBase>(copyOfGrid);
        metadataOf->removeMeta(GridBase::META_FILE_DELAYED_LOAD);
        if (io::getWriteGridStatsMetadata(os)) {
            metadataOf->addStatsMetadata();
            metadataOf->insertMeta(GridBase::META_FILE_COMPRESSION,
                                   StringMetadata(io::compressionToString(io::getDataCompression(os))));
        }
        copyOfGrid->writeMeta(os);
        grid->writeTransform(os);
        grid->writeTopology(os);
        gd.setBlockPos(os.tellp());
        grid->writeBuffers(os);
        gd.setEndPos(os.tellp());
        os.seekp(offsetPos, std::ios_base::beg);
        gd.writeStreamPos(os);
        gd.seekToEnd(os);
    }
};

}  // namespace aniso::_internal
