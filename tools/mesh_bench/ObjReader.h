// Reads back an OBJ that writeObj wrote (v, vn, f a//a b//b c//c) into a TriangleMesh: the
// floats are printed shortest-round-trip, so the mesh read is the one written, bit for bit.
// Exits on an unreadable file (a bench tool's helper, not library code).
#pragma once

#include "surface/Mesh.h"

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace mesh_bench {

inline aniso::TriangleMesh readObj(const std::string& path) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "cannot read %s\n", path.c_str());
        std::exit(1);
    }
    aniso::TriangleMesh mesh;
    std::string line;
    while (std::getline(in, line)) {
        const char* p = line.c_str();
        char* end = nullptr;
        if (line.rfind("v ", 0) == 0 || line.rfind("vn ", 0) == 0) {
            const bool normal = line[1] == 'n';
            p += normal ? 3 : 2;
            Eigen::Vector3f v;
            for (int k = 0; k < 3; ++k) v[k] = std::strtof(p, &end), p = end;
            (normal ? mesh.normals : mesh.vertices).push_back(v);
        } else if (line.rfind("f ", 0) == 0) {
            p += 2;
            std::array<std::uint32_t, 3> t{};
            for (int k = 0; k < 3; ++k) {
                t[k] = std::uint32_t(std::strtoul(p, &end, 10) - 1);
                p = end;
                if (p[0] == '/' && p[1] == '/') std::strtoul(p + 2, &end, 10), p = end;
            }
            mesh.triangles.push_back(t);
        }
    }
    return mesh;
}

}  // namespace mesh_bench
