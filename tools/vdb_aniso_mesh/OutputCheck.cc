#include "OutputCheck.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace aniso::tool {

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
    unsigned long long v = 0, f = 0;
    bool lastComplete = true;
    while (std::getline(in, line)) {
        lastComplete = !in.eof();  // getline hit the end before a '\n': a cut last line
        if (line.size() >= 2 && line[0] == 'v' && line[1] == ' ') ++v;
        else if (line.size() >= 2 && line[0] == 'f' && line[1] == ' ') ++f;
    }
    return lastComplete && v == wantV && f == wantF;
}

bool completeVdb(const std::string& path) {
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
