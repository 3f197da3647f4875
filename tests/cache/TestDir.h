// A fresh folder per test (tests run as separate, possibly parallel, processes).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

class TestDir : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir = std::filesystem::temp_directory_path() /
              ("aniso_cache_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
               std::to_string(::getpid()));
        std::filesystem::remove_all(dir);
        std::filesystem::create_directories(dir);
    }
    void TearDown() override { std::filesystem::remove_all(dir); }

    std::string file(const std::string& name) const { return (dir / name).string(); }
    /// Names in the test folder (to check that no temporary file is left behind).
    std::vector<std::string> listing() const {
        std::vector<std::string> names;
        for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }
    static void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }
    static std::string readBytes(const std::string& path) {
        std::ifstream in(path, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    }

    std::filesystem::path dir;
};

/// Runs `body`, expects it to throw `E`, and returns the message ("" if nothing was thrown).
template <typename E, typename F>
std::string thrownMessage(F&& body) {
    try {
        body();
    } catch (const E& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "unexpected exception type: " << e.what();
        return {};
    }
    ADD_FAILURE() << "nothing was thrown";
    return {};
}

/// Expects `text` to contain `part` (no gmock on this machine).
#define EXPECT_CONTAINS(text, part)                                                        \
    EXPECT_NE(std::string(text).find(part), std::string::npos)                            \
        << "\"" << (text) << "\" does not contain \"" << (part) << "\""
