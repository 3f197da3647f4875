// Reading particle frames from any supported file, detected by content, not by extension.
#pragma once

#include "core/ParticleFrame.h"

#include <cstdint>
#include <functional>
#include <string>

namespace aniso {

enum class ParticleFormat {
    Unknown,
    H5Part,     ///< our cache layout (HDF5, Step#k groups); docs/cache_format.md
    PySph,      ///< PySPH output (HDF5, /particles/<array>/arrays/<prop>)
    BgeoV5,     ///< classic Houdini BGEO V5 (gzip or plain); partio / SPlisHSPlasH / .bhclassic
    VtkLegacy,  ///< legacy VTK (ASCII or big-endian binary), POLYDATA or UNSTRUCTURED_GRID POINTS
    VdbPoints,  ///< OpenVDB .vdb file (points::PointDataGrid); read by a registered reader
                ///< (formats/ReaderRegistry.h, vdb/VdbPointsReader.h)
};

const char* formatName(ParticleFormat format);

/// Looks at the first bytes (HDF5 signature, gzip magic + "Bgeo", "# vtk DataFile", OpenVDB's
/// magic number 0x56444220 as a little-endian int64), and for HDF5 at the group layout. A .vdb
/// file is VdbPoints whatever grids it holds (its reader says when it has no PointDataGrid). Throws InputError for a missing file or a directory.
ParticleFormat detectParticleFormat(const std::string& path);

struct ReadOptions {
    /// Frame to read from a multi-step H5Part file (by `frame` attribute, else step index);
    /// kNoFrame reads Step#0.
    std::int64_t frame = ParticleFrame::kNoFrame;
    /// PySPH: name of the particle array to read (empty: "fluid", else the only array).
    std::string pysphArray;
    /// OpenVDB points: name of the PointDataGrid to read (empty: the first by name;
    /// vdb/VdbPointsReader.h).
    std::string vdbPointsGrid;
    /// HDF5 files (H5Part, PySPH) are read first in a forked child process, so that a corrupt
    /// file that crashes the HDF5 library gives an InputError instead of killing this process
    /// (cache/Hdf5Lock.h). Costs one fork and a second read. (The programs turn it off when the
    /// environment variable ANISO_READ_ISOLATION is "0": tools/common/ReadIsolation.h.)
    bool isolateHdf5 = true;
    /// Longest time the child may take, seconds; then it is killed and the read is an InputError
    /// (HDF5 can also loop in H5HG_read on a corrupt file). A sound 50M-particle frame reads in
    /// ~10 s from local disk.
    double isolationTimeout = 120;
};

/// For an HDF5 file: runs `read` (a read of `path`) first in a forked child process, as
/// readParticleFile does with isolateHdf5, and throws its InputError when the HDF5 library crashed
/// there or took more than `timeoutSeconds`; otherwise returns (the caller then reads here). Does
/// nothing for other files and in such a child.
void readHdf5InChildFirst(const std::string& path, const std::function<void()>& read, double timeoutSeconds = 120);

/// Reads one frame from any supported format. Throws InputError naming the file and problem
/// (also when the HDF5 library crashed or hung reading the file in the isolating child).
ParticleFrame readParticleFile(const std::string& path, const ReadOptions& options = {});

}  // namespace aniso
