// Meshes a synthetic sphere through the installed library and checks the mesh against the
// sphere: every vertex within 0.75 r of the radius R_v of the ball with the particles' volume
// (n cells of (2r)^3), a closed mesh (Euler characteristic 2). Exit 0 when it holds, 1 otherwise.
#include "vdb/ReconstructSurface.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <utility>
#include <vector>

int main() {
    const double r = 0.025, R = 12 * r;  // particle radius, sphere radius: world units
    std::vector<float> xyz;              // lattice points of spacing 2r inside the sphere
    for (int i = -7; i <= 7; ++i)
        for (int j = -7; j <= 7; ++j)
            for (int k = -7; k <= 7; ++k)
                if (std::sqrt(double(i * i + j * j + k * k)) * 2 * r <= R + 1e-9)
                    xyz.insert(xyz.end(), {float(2 * r * i), float(2 * r * j), float(2 * r * k)});
    aniso::SurfaceSettings settings;
    settings.particleRadius = r;
    const aniso::SurfaceResult surface =
        aniso::reconstructSurface(aniso::Vec3ArrayView(xyz.data(), xyz.size() / 3), settings);

    const aniso::TriangleMesh& mesh = surface.mesh;
    double lo = 1e300, hi = 0;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        const double d = mesh.worldVertex(i).norm();
        lo = std::min(lo, d);
        hi = std::max(hi, d);
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const auto& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t a = t[e], b = t[(e + 1) % 3];
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    const long euler = long(mesh.vertices.size()) - long(edges.size()) + long(mesh.triangles.size());
    std::printf("consumer: %zu particles, %zu vertices, %zu triangles, |x| in [%.4f, %.4f] (R = %.4f), "
                "Euler characteristic %ld\n",
                xyz.size() / 3, mesh.vertices.size(), mesh.triangles.size(), lo, hi, R, euler);
    const double Rv = std::cbrt(3.0 * double(xyz.size() / 3) * 8 * r * r * r / (4 * M_PI));
    std::printf("consumer: the ball of the particles' volume has radius %.4f\n", Rv);
    const bool ok = mesh.triangles.size() > 1000 && lo > Rv - 0.75 * r && hi < Rv + 0.75 * r && euler == 2;
    std::puts(ok ? "consumer: OK" : "consumer: FAILED");
    return ok ? 0 : 1;
}
