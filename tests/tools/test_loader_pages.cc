// releaseLoaderPages (tools/common/LoaderPages.h): the loaded objects' large read-only segments
// leave the process's resident set, and read back unchanged afterwards.
#include "../../tools/common/LoaderPages.h"

#include <gtest/gtest.h>

#include <elf.h>
#include <link.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace {

struct Segment {
    const unsigned char* begin = nullptr;
    std::size_t bytes = 0;
};

/// Segments of this size or more are released by the test (bytes): libc's and libstdc++'s
/// read-only segments qualify (the programs' 1 MiB default picks libopenvdb's, not loaded here).
constexpr std::size_t kMinSegmentBytes = std::size_t(64) << 10;

/// dl_iterate_phdr's callback: the read-only, non-executable loaded segments of kMinSegmentBytes or more.
int collectReadOnlySegments(dl_phdr_info* object, std::size_t, void* data) {
    auto& segments = *static_cast<std::vector<Segment>*>(data);
    for (int i = 0; i < object->dlpi_phnum; ++i) {
        const ElfW(Phdr)& segment = object->dlpi_phdr[i];
        if (segment.p_type == PT_LOAD && (segment.p_flags & (PF_W | PF_X)) == 0 &&
            segment.p_filesz >= kMinSegmentBytes)
            segments.push_back({reinterpret_cast<const unsigned char*>(object->dlpi_addr + segment.p_vaddr),
                                std::size_t(segment.p_filesz)});
    }
    return 0;
}

/// The process's resident file-backed pages, RssFile of /proc/self/status (KiB); -1 without it.
long residentFileKiB() {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("RssFile:", 0) == 0) return std::stol(line.substr(8));
    return -1;
}

/// FNV-1a of every byte of the segment (which makes every page of it resident).
std::uint64_t checksum(const Segment& segment) {
    std::uint64_t hash = 1469598103934665603ull;
    for (std::size_t i = 0; i < segment.bytes; ++i) hash = (hash ^ segment.begin[i]) * 1099511628211ull;
    return hash;
}

}  // namespace

TEST(LoaderPages, LargeReadOnlySegmentsLeaveTheResidentSetAndReadBackUnchanged) {
    std::vector<Segment> segments;
    dl_iterate_phdr(collectReadOnlySegments, &segments);
    if (segments.empty()) GTEST_SKIP() << "no read-only segment of 64 KiB or more is loaded";
    std::vector<std::uint64_t> before;
    std::size_t bytes = 0;
    for (const Segment& segment : segments) {
        before.push_back(checksum(segment));
        bytes += segment.bytes;
    }
    const long residentBefore = residentFileKiB();
    if (residentBefore < 0) GTEST_SKIP() << "no RssFile in /proc/self/status";

    const double advisedMiB = aniso::tool::releaseLoaderPages(kMinSegmentBytes);
    const long releasedKiB = residentBefore - residentFileKiB();

    // Whole pages inside each segment: at most two partial pages a segment are kept. Reading
    // /proc/self/status itself faults some of libc's and libstdc++'s read-only pages back (with
    // the kernel's fault-around, 16 pages a fault): half of them is the bound checked.
    const double pageKiB = 4.0;
    const double segmentsKiB = double(bytes) / 1024.0;
    EXPECT_GE(advisedMiB * 1024.0, segmentsKiB - 2.0 * pageKiB * double(segments.size()));
    EXPECT_GE(double(releasedKiB), 0.5 * (segmentsKiB - 2.0 * pageKiB * double(segments.size())))
        << segments.size() << " segments of " << segmentsKiB << " KiB, advised " << advisedMiB << " MiB";
    for (std::size_t i = 0; i < segments.size(); ++i) EXPECT_EQ(checksum(segments[i]), before[i]) << "segment " << i;
}
