#include "OutputCheck.h"

#include "vdb/SurfacePipeline.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace aniso::tool {

namespace {

/// Parses `count` numbers at `p` (space-separated), leaving p after them.
bool floats(const char*& p, int count) {
    for (int k = 0; k < count; ++k) {
        if (*p != ' ') return false;
        ++p;
        char* end = nullptr;
        const float v = std::strtof(p, &end);
        if (end == p || !std::isfinite(v)) return false;
        p = end;
    }
    return true;
}

/// A face "f a b c" or "f a//a b//b c//c" with 1 <= index <= vertices.
bool face(const char*& p, unsigned long long vertices) {
    for (int k = 0; k < 3; ++k) {
        if (*p != ' ') return false;
        ++p;
        for (int part = 0; part < 2; ++part) {
            if (*p < '0' || *p > '9') return false;
            char* end = nullptr;
            const unsigned long long i = std::strtoull(p, &end, 10);
            if (i < 1 || i > vertices) return false;
            p = end;
            if (part == 0) {
                if (p[0] != '/' || p[1] != '/') break;
                p += 2;
            }
        }
    }
    return true;
}

}  // namespace

bool completeObj(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::string line;
    if (!std::getline(in, line)) return false;
    unsigned long long wantV = 0, wantF = 0;
    if (line == "# vdb_aniso_mesh: empty mesh (0 vertices, 0 triangles)") {
        wantV = wantF = 0;
    } else if (std::sscanf(line.c_str(), "# vdb_aniso_mesh: %llu vertices, %llu triangles", &wantV, &wantF) != 2) {
        return false;  // not ours, or cut inside the header
    }
    // Every line parses (a cut or overwritten file fails here), and the counts match the header.
    unsigned long long v = 0, vn = 0, f = 0;
    while (std::getline(in, line)) {
        if (in.eof()) return false;  // the last line has no '\n': cut
        const char* p = line.c_str();
        if (line.rfind("v ", 0) == 0) {
            ++p;
            if (!floats(p, 3)) return false;
            ++v;
        } else if (line.rfind("vn ", 0) == 0) {
            p += 2;
            if (!floats(p, 3)) return false;
            ++vn;
        } else if (line.rfind("f ", 0) == 0) {
            ++p;
            if (!face(p, wantV)) return false;
            ++f;
        } else if (line.rfind("#", 0) == 0) {
            continue;
        } else {
            return false;
        }
        if (*p != '\0') return false;  // trailing garbage
    }
    return v == wantV && f == wantF && (vn == 0 || vn == v);
}

bool completeVdb(const std::string& path) {
    if (!vdbMatchesItsUuid(path)) return false;  // damaged: never given to OpenVDB
    try {
        openvdb::initialize();
        openvdb::io::File file(path);
        file.open(false);  // no delayed loading: read everything now
        bool surface = false;
        for (auto name = file.beginName(); name != file.endName(); ++name) {
            openvdb::GridBase::Ptr grid = file.readGrid(name.gridName());
            if (!grid) return false;
            surface = surface || name.gridName() == "surface";
        }
        file.close();
        return surface;
    } catch (...) {
        return false;
    }
}

}  // namespace aniso::tool
