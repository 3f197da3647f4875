// What takes the finished mesh while the pipeline goes on (vdb/MeshConsumerThread.h runs it).
#pragma once

#include <functional>

namespace aniso {

class MeshSource;  // io/MeshSource.h

/// Takes a finished mesh (world units, smoothed; no velocities: the OBJ has none) on a thread of
/// its own. It reads the mesh's arrays only during the call, in ranges of at most
/// mesh.maxRange() elements; its exception is the reconstruction's.
using MeshConsumer = std::function<void(const MeshSource& mesh)>;

}  // namespace aniso
