#include "LoaderPages.h"

#include <sys/mman.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace aniso::tool {

namespace {
struct Mapping {
    std::uintptr_t begin = 0, end = 0;
    bool readOnlyPrivateFile = false;  ///< "r--p" with a path
    long rssKiB = 0, privateDirtyKiB = 0, anonymousKiB = 0;
};

/// Every mapping of /proc/self/smaps with the fields releaseLoaderPages needs.
std::vector<Mapping> readMappings() {
    std::vector<Mapping> maps;
    std::ifstream smaps("/proc/self/smaps");
    std::string line;
    while (std::getline(smaps, line)) {
        unsigned long long begin = 0, end = 0;
        char perms[8] = {0};
        unsigned long long offset = 0;
        int pathAt = 0;
        if (std::sscanf(line.c_str(), "%llx-%llx %7s %llx %*s %*s %n", &begin, &end, perms, &offset, &pathAt) >= 4 &&
            line.find(':') > line.find(' ')) {  // a header line ("Rss:" lines have ':' before any space)
            Mapping m;
            m.begin = begin;
            m.end = end;
            m.readOnlyPrivateFile = std::strcmp(perms, "r--p") == 0 && pathAt > 0 &&
                                    pathAt < int(line.size()) && line[pathAt] == '/';
            maps.push_back(m);
            continue;
        }
        if (maps.empty()) continue;
        long kib = 0;
        if (std::sscanf(line.c_str(), "Rss: %ld kB", &kib) == 1) maps.back().rssKiB = kib;
        else if (std::sscanf(line.c_str(), "Private_Dirty: %ld kB", &kib) == 1) maps.back().privateDirtyKiB = kib;
        else if (std::sscanf(line.c_str(), "Anonymous: %ld kB", &kib) == 1) maps.back().anonymousKiB = kib;
    }
    return maps;
}
}  // namespace

double releaseLoaderPages() {
    long released = 0;
    for (const Mapping& m : readMappings()) {
        if (!m.readOnlyPrivateFile || m.privateDirtyKiB != 0 || m.anonymousKiB != 0 || m.rssKiB < 1024) continue;
        if (madvise(reinterpret_cast<void*>(m.begin), m.end - m.begin, MADV_DONTNEED) == 0) released += m.rssKiB;
    }
    return double(released) / 1024.0;
}

}  // namespace aniso::tool
