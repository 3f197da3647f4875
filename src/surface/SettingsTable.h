// The parameter table: every SurfaceSettings field declared once, with its readable name, the
// paper's symbol, unit, valid range, description and cost. The settings' range checks
// (validateSettings), the command line's options and --help, and the Python module's keyword
// arguments are derived from it, so they cannot drift. The defaults are SurfaceSettings{}'s own
// initialisers, read through the member pointers.
#pragma once

#include "surface/SurfaceSettings.h"

#include <string>
#include <vector>

namespace aniso {

/// Shortest text that reads back as the same double ("0.5", "1e-05", "2e+09").
std::string formatNumber(double value);

enum class SettingType {
    Real,     ///< double
    Integer,  ///< int
    Length,   ///< Length: world units, or radii with a trailing 'r'
    Choice,   ///< an enum, named by text ("wang", "volume", "iterative")
};

/// A setting's valid values. Written so that NaN is outside every range; infinity is outside
/// unless `infiniteAllowed`.
struct SettingRange {
    enum class Kind { Any, Greater, AtLeast, Closed, Open };
    Kind kind = Kind::Any;
    double low = 0, high = 0;
    bool infiniteAllowed = false;
    bool contains(double value) const;
    /// "> 0", ">= 1", "in [0, 1]", "in (0, 1)"; empty for Any.
    std::string text() const;
};

/// The names of an enum setting's values, in the enum's order, and its access.
struct SettingChoices {
    std::vector<const char*> names;
    int (*get)(const SurfaceSettings&) = nullptr;
    void (*set)(SurfaceSettings&, int) = nullptr;
};

struct SettingDescriptor {
    const char* field;        ///< the SurfaceSettings member ("kr"): what SettingError names
    const char* name;         ///< readable name, OpenVDB style ("allowedAnisotropyRatio")
    const char* symbol;       ///< the paper's symbol ("k_r"); "" when it has none
    SettingType type;
    const char* unit;         ///< "world units", "voxels", "GiB", "degrees"; "" when unitless
    SettingRange range;
    /// What NaN means for an optional setting ("the cache's particle_radius"); nullptr: NaN is
    /// refused like any value out of range.
    const char* unset;
    const char* description;  ///< lower case, no final stop; the range and unit are appended
    const char* cost;         ///< effect on cost or result ("cost grows as l^3"); "" when none
    double SurfaceSettings::*real = nullptr;
    int SurfaceSettings::*integer = nullptr;
    Length SurfaceSettings::*length = nullptr;
    SettingChoices choices = {};
    /// Its key in a program's settings JSON (the stats, the .vdb's aniso_settings): "kr", "neps".
    const char* jsonKey = "";
    /// Its value as the stages use it (ResolvedSettings: world units, per-method defaults filled
    /// in; a choice's index).
    double (*resolved)(const ResolvedSettings&) = nullptr;
};

/// Every SurfaceSettings field, once, in the order the command line's --help lists them.
const std::vector<SettingDescriptor>& settingsTable();

/// The entry whose field or readable name is `name`; nullptr when none.
const SettingDescriptor* findSetting(const std::string& name);

/// The value of `setting` in `settings` as text: "4", "0.5r", "wang"; "nan" for an unset one.
std::string settingValueText(const SettingDescriptor& setting, const SurfaceSettings& settings);

/// The default (SurfaceSettings{}) as help shows it: "4", "0.5r", "wang", or the meaning of an
/// unset one ("the cache's particle_radius"), "no limit" for an allowed infinity.
std::string settingDefaultText(const SettingDescriptor& setting);

/// Sets `setting` from text as settingValueText writes it (a number; a length "0.5r" or world
/// units; a choice's name). Throws SettingError naming the field ("kr abc: not a number").
/// Does not check the range (validateSetting does).
void setSettingFromText(const SettingDescriptor& setting, SurfaceSettings& settings, const std::string& text);

/// Sets a Real, Integer (must be a whole number) or Length (world units) setting from a number.
/// Throws SettingError naming the field for a Choice or a fractional integer.
void setSettingFromNumber(const SettingDescriptor& setting, SurfaceSettings& settings, double value);

/// Throws SettingError naming the field, its value and the table's range when out of range.
void validateSetting(const SettingDescriptor& setting, const SurfaceSettings& settings);

/// One line of help: "k_r: largest ratio of kernel axes, >= 1. Default: 4."
std::string settingHelp(const SettingDescriptor& setting);

}  // namespace aniso
