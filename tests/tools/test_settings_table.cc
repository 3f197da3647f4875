// The parameter table (surface/SettingsTable.h): complete, defaults as SurfaceSettings{}, every
// range refused with the table's own range text.
#include "surface/SettingsTable.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

using namespace aniso;

namespace {

/// Converts to any member type: counts an aggregate's fields by brace initialisation.
struct AnyField {
    template <typename T>
    operator T() const;
};

}  // namespace

// Counting fields of an aggregate: T{AnyField x N} is well-formed for N up to the field count.
namespace {
template <typename T, typename = void, typename... A>
struct Initialisable : std::false_type {};
template <typename T, typename... A>
struct Initialisable<T, std::void_t<decltype(T{std::declval<A>()...})>, A...> : std::true_type {};

template <typename T, typename... A>
constexpr std::size_t countFields() {
    if constexpr (Initialisable<T, void, A..., AnyField>::value) return countFields<T, A..., AnyField>();
    else return sizeof...(A);
}

/// The address of the member an entry points to, within `s`.
const void* memberOf(const SettingDescriptor& d, SurfaceSettings& s) {
    switch (d.type) {
        case SettingType::Real: return &(s.*d.real);
        case SettingType::Integer: return &(s.*d.integer);
        case SettingType::Length: return &(s.*d.length);
        case SettingType::Choice: return nullptr;
    }
    return nullptr;
}

/// Whether `a` and `b` agree on the field of `d` (NaN equals NaN: "not given").
bool sameValue(const SettingDescriptor& d, const SurfaceSettings& a, const SurfaceSettings& b) {
    return settingValueText(d, a) == settingValueText(d, b);
}
}  // namespace

TEST(SettingsTable, EveryFieldOfSurfaceSettingsOnce) {
    // A field added to SurfaceSettings without a row here fails this count.
    EXPECT_EQ(settingsTable().size(), countFields<SurfaceSettings>());
    std::set<std::string> fields, names;
    std::set<const void*> members;
    SurfaceSettings s;
    for (const SettingDescriptor& d : settingsTable()) {
        EXPECT_TRUE(fields.insert(d.field).second) << d.field;
        EXPECT_TRUE(names.insert(d.name).second) << d.name;
        EXPECT_GT(std::strlen(d.description), 0u) << d.field;
        if (const void* member = memberOf(d, s)) { EXPECT_TRUE(members.insert(member).second) << d.field; }
        EXPECT_EQ(findSetting(d.field), &d);
        EXPECT_EQ(findSetting(d.name), &d);
        // Each choice's name is in its description (the help lists them).
        for (const char* choice : d.choices.names) EXPECT_NE(std::strstr(d.description, choice), nullptr) << choice;
    }
}

TEST(SettingsTable, DefaultsAreSurfaceSettingsDefaults) {
    // Every field moved away from its default, then set back from the table's default text.
    const SurfaceSettings defaults;
    SurfaceSettings s;
    for (const SettingDescriptor& d : settingsTable()) {
        switch (d.type) {
            case SettingType::Real: s.*d.real = 123.25; break;
            case SettingType::Integer: s.*d.integer = 123; break;
            case SettingType::Length: s.*d.length = Length{123.25, false}; break;
            case SettingType::Choice: d.choices.set(s, int(d.choices.names.size()) - 1 - d.choices.get(defaults)); break;
        }
        EXPECT_FALSE(sameValue(d, s, defaults)) << d.field;
    }
    for (const SettingDescriptor& d : settingsTable()) {
        setSettingFromText(d, s, settingValueText(d, defaults));
        EXPECT_TRUE(sameValue(d, s, defaults)) << d.field << ": " << settingValueText(d, s);
        const std::string help = settingHelp(d);
        EXPECT_NE(help.find("Default: " + settingDefaultText(d) + "."), std::string::npos) << help;
    }
    EXPECT_NO_THROW(validateSettings(s));
}

TEST(SettingsTable, OutOfRangeRefusedWithTheTablesRange) {
    int checked = 0;
    for (const SettingDescriptor& d : settingsTable()) {
        if (d.range.kind == SettingRange::Kind::Any) continue;
        const bool exclusiveLow = d.range.kind == SettingRange::Kind::Greater || d.range.kind == SettingRange::Kind::Open;
        std::vector<double> outside = {exclusiveLow ? d.range.low : d.range.low - 1};
        if (d.range.kind == SettingRange::Kind::Closed || d.range.kind == SettingRange::Kind::Open)
            outside.push_back(d.range.kind == SettingRange::Kind::Open ? d.range.high : d.range.high + 1);
        for (const double value : outside) {
            SurfaceSettings s;
            setSettingFromNumber(d, s, value);
            try {
                validateSettings(s);
                ADD_FAILURE() << d.field << " " << value << " accepted";
            } catch (const SettingError& e) {
                EXPECT_EQ(e.setting, d.field);
                EXPECT_NE(std::string(e.what()).find("must be " + d.range.text()), std::string::npos) << e.what();
                ++checked;
            }
            // Just inside is accepted.
            const double inside = value < d.range.low + 0.5 || d.range.kind == SettingRange::Kind::AtLeast ||
                                          d.range.kind == SettingRange::Kind::Greater
                                      ? (exclusiveLow ? d.range.low + 0.5 : d.range.low)
                                      : (d.range.kind == SettingRange::Kind::Open ? d.range.high - 0.5 : d.range.high);
            setSettingFromNumber(d, s, d.type == SettingType::Integer ? std::ceil(inside) : inside);
            EXPECT_NO_THROW(validateSettings(s)) << d.field << " " << inside;
        }
    }
    EXPECT_GE(checked, 15);
}

TEST(SettingsTable, TextErrorsNameTheField) {
    SurfaceSettings s;
    try {
        setSettingFromText(*findSetting("allowedAnisotropyRatio"), s, "abc");
        ADD_FAILURE();
    } catch (const SettingError& e) {
        EXPECT_EQ(e.setting, "kr");
        EXPECT_EQ(std::string(e.what()), "kr abc: not a number");
    }
    try {
        setSettingFromText(*findSetting("method"), s, "marching");
        ADD_FAILURE();
    } catch (const SettingError& e) {
        EXPECT_EQ(std::string(e.what()), "method marching: expected isotropic, zhu-bridson, yu-turk or wang");
    }
    EXPECT_THROW(setSettingFromNumber(*findSetting("nEps"), s, 2.5), SettingError);
    setSettingFromText(*findSetting("voxelSize"), s, "0.25r");
    EXPECT_EQ(s.voxelSize.str(), "0.25r");
    setSettingFromNumber(*findSetting("voxelSize"), s, 0.01);
    EXPECT_EQ(s.voxelSize.str(), "0.01");
    // An unset optional setting is valid; an explicit infinity only where the table allows it.
    s = {};
    s.memoryLimitGiB = INFINITY;
    EXPECT_NO_THROW(validateSettings(s));
    s.kr = INFINITY;
    EXPECT_THROW(validateSettings(s), SettingError);
}
