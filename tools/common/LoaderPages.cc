#include "LoaderPages.h"

#include <elf.h>
#include <link.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>

namespace aniso::tool {

namespace {
struct Walk {
    std::uintptr_t minSegmentBytes = 0;
    std::uintptr_t pageBytes = 4096;
    std::uintptr_t advisedBytes = 0;
};

/// True when the loader wrote into the object's read-only segments (text relocations): those
/// pages are private copies, which MADV_DONTNEED would discard.
bool hasTextRelocations(const dl_phdr_info& object) {
    for (int i = 0; i < object.dlpi_phnum; ++i) {
        const ElfW(Phdr)& segment = object.dlpi_phdr[i];
        if (segment.p_type != PT_DYNAMIC) continue;
        for (auto* entry = reinterpret_cast<const ElfW(Dyn)*>(object.dlpi_addr + segment.p_vaddr);
             entry->d_tag != DT_NULL; ++entry) {
            if (entry->d_tag == DT_TEXTREL) return true;
            if (entry->d_tag == DT_FLAGS && (entry->d_un.d_val & DF_TEXTREL) != 0) return true;
        }
    }
    return false;
}

/// True when [begin, end) overlaps the object's RELRO range (relocated, then made read-only).
bool overlapsRelro(const dl_phdr_info& object, std::uintptr_t begin, std::uintptr_t end) {
    for (int i = 0; i < object.dlpi_phnum; ++i) {
        const ElfW(Phdr)& segment = object.dlpi_phdr[i];
        if (segment.p_type != PT_GNU_RELRO) continue;
        const std::uintptr_t relroBegin = object.dlpi_addr + segment.p_vaddr;
        if (begin < relroBegin + segment.p_memsz && relroBegin < end) return true;
    }
    return false;
}

/// dl_iterate_phdr's callback: drops the whole pages of every large read-only, non-executable
/// loaded segment of one object (its symbol and string tables, hash tables, read-only data).
int releaseObject(dl_phdr_info* object, std::size_t, void* data) {
    Walk& walk = *static_cast<Walk*>(data);
    if (object->dlpi_name == nullptr || hasTextRelocations(*object)) return 0;
    for (int i = 0; i < object->dlpi_phnum; ++i) {
        const ElfW(Phdr)& segment = object->dlpi_phdr[i];
        if (segment.p_type != PT_LOAD || (segment.p_flags & (PF_W | PF_X)) != 0 ||
            segment.p_filesz < walk.minSegmentBytes)
            continue;
        const std::uintptr_t first = object->dlpi_addr + segment.p_vaddr;
        const std::uintptr_t begin = (first + walk.pageBytes - 1) & ~(walk.pageBytes - 1);
        const std::uintptr_t end = (first + segment.p_filesz) & ~(walk.pageBytes - 1);  // file-backed part
        if (end <= begin || overlapsRelro(*object, begin, end)) continue;
        if (madvise(reinterpret_cast<void*>(begin), end - begin, MADV_DONTNEED) == 0)
            walk.advisedBytes += end - begin;
    }
    return 0;
}
}  // namespace

double releaseLoaderPages(std::size_t minSegmentBytes) {
    Walk walk;
    walk.minSegmentBytes = minSegmentBytes;
    const long pageBytes = sysconf(_SC_PAGESIZE);
    if (pageBytes > 0) walk.pageBytes = static_cast<std::uintptr_t>(pageBytes);
    dl_iterate_phdr(releaseObject, &walk);
    return double(walk.advisedBytes) / (1024.0 * 1024.0);
}

}  // namespace aniso::tool
