// Is an existing output complete? Used by --skip-existing: a truncated or unreadable file
// (a copy cut short, a full disk outside our atomic writes) is redone, never skipped.
#pragma once

#include <string>

namespace aniso::tool {

/// An OBJ written by writeObj: its header's vertex and triangle counts match the `v` and `f`
/// lines, and the last line is complete.
bool completeObj(const std::string& path);

/// A .vdb whose header UUID is the hash of its bytes (as writeVdb leaves it: any damage is
/// found before OpenVDB parses it), that OpenVDB opens, whose every grid reads, with a
/// `surface` grid.
bool completeVdb(const std::string& path);

}  // namespace aniso::tool
