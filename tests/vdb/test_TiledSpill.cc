// The tiled pipeline with a MeshSpill (vdb/TiledSurface.h, io/MeshSpill.h): the merged mesh goes
// to disk tile by tile and is not held, the grids stay byte for byte those of the tiled run
// without it, and the .obj written from the spill is the .obj of that run's mesh, byte for byte.
#include "formats/ParticleFileReader.h"
#include "io/MeshSpill.h"
#include "io/MeshWriter.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/TiledSurface.h"
#include "support/GridBytes.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

using namespace aniso;

namespace {

namespace fs = std::filesystem;

std::string fileBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(TiledSpill, ObjFromTheSpillIsTheTiledObj) {
    ParticleFrame f = readParticleFile(std::string(ANISO_TEST_DATA_DIR) + "/external/dam_break_frame_9_6859_particles.bgeo");
    for (const Vec3d& p : f.position) f.velocity.push_back(Vec3f(float(-p.y()), float(p.x()), 0.5f));
    SurfaceSettings given;
    given.particleRadius = 0.025;
    given.voxelSize = Length{0.75, true};
    const ResolvedSettings s = resolveSettings(given, 0.025);
    const fs::path dir = fs::temp_directory_path() / ("aniso_tiled_spill_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (int k : {2, 3}) {
        const std::string what = std::to_string(k * k * k) + " tiles";
        TileCounts counts;
        counts.n = {k, k, k};
        StageTimer t0, t1;
        const SurfaceResult held = reconstructSurfaceTiled(f, s, counts, t0);
        MeshSpill spill((dir / "spilled.obj").string());
        const SurfaceResult streamed = reconstructSurfaceTiled(f, s, counts, t1, nullptr, nullptr, &spill);
        ASSERT_TRUE(spill.finished()) << what;
        EXPECT_TRUE(streamed.mesh.vertices.empty() && streamed.mesh.triangles.empty()) << what << ": the mesh is held";
        EXPECT_EQ(spill.vertexCount(), held.mesh.vertices.size()) << what;
        EXPECT_EQ(spill.triangleCount(), held.mesh.triangles.size()) << what;
        EXPECT_EQ(streamed.mesh.origin, held.mesh.origin) << what;
        EXPECT_TRUE(treeBytesOrNone(streamed.grids->density) == treeBytesOrNone(held.grids->density)) << what << " density";
        EXPECT_TRUE(treeBytesOrNone(streamed.grids->surface) == treeBytesOrNone(held.grids->surface)) << what << " surface";
        EXPECT_TRUE(treeBytesOrNone(streamed.grids->velocity) == treeBytesOrNone(held.grids->velocity)) << what << " v";
        writeObj(held.mesh, (dir / "held.obj").string());
        writeObj(spill, (dir / "spilled.obj").string());
        EXPECT_GT(held.mesh.triangles.size(), 1000u) << what;
        EXPECT_TRUE(fileBytes(dir / "held.obj") == fileBytes(dir / "spilled.obj")) << what << ": the .obj differs";
    }
    fs::remove_all(dir);
}
