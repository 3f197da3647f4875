#include "SphTestUtil.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

namespace sphtest {

aniso::sph::SceneConfig tankScene(aniso::Vec3d tank, aniso::Vec3d fluidMax, double radius) {
    aniso::sph::SceneConfig s;
    s.path = "(test scene)";
    s.name = "test";
    s.particleRadius = radius;
    const double H = fluidMax.y();
    s.speedOfSound = 10 * std::sqrt(2 * 9.81 * H);
    s.viscosity = 0.02;
    s.wallFriction = 0.0;
    s.gravity = aniso::Vec3d(0, -9.81, 0);
    s.fps = 25;
    s.endTime = 1;
    s.container = {aniso::Vec3d::Zero(), tank};
    s.fluid.push_back({aniso::Vec3d::Zero(), fluidMax});
    return s;
}

std::string scratchDir(const std::string& name) {
    // One folder per test and name: ctest runs the tests of test_sph in parallel processes.
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string test = info ? std::string(info->test_suite_name()) + "." + info->name() : "none";
    const std::string dir = std::string(ANISO_BINARY_DIR) + "/test_sph_scratch/" + test + "/" + name;
    std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
    return dir;
}

std::string writeFile(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
    return path;
}

}  // namespace sphtest
