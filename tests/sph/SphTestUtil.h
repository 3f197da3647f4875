#pragma once

#include "sph/SceneConfig.h"

#include <string>

namespace sphtest {

/// A scene written in code: a box of fluid in a closed tank, SI units.
aniso::sph::SceneConfig tankScene(aniso::Vec3d tank, aniso::Vec3d fluidMax, double radius);
/// A fresh empty folder under the build tree.
std::string scratchDir(const std::string& name);
/// Writes text to a file and returns the path.
std::string writeFile(const std::string& path, const std::string& text);

}  // namespace sphtest
