// The settings as the Python module takes them: one keyword argument a row of the parameter
// table (surface/SettingsTable.h), named in Python's style.
#pragma once

#include "surface/SettingsTable.h"

#include <pybind11/pybind11.h>

#include <string>

namespace aniso::python {

/// The keyword of a table row: its readable name in snake case ("allowedAnisotropyRatio" ->
/// "allowed_anisotropy_ratio"), "radius" for the particle radius.
std::string keywordOf(const SettingDescriptor& setting);

/// A SettingError's message with the keyword in place of the field ("kr 0.5: must be >= 1" ->
/// "allowed_anisotropy_ratio 0.5: must be >= 1").
std::string keywordMessage(const SettingError& error);

/// Sets the settings named in `kwargs` (numbers, lengths as numbers in world units or text
/// "0.5r", choices as text; None for an optional one: not given) and checks their ranges.
/// Throws pybind11::value_error naming the keyword, pybind11::type_error for an unknown keyword.
SurfaceSettings settingsFromKeywords(const pybind11::dict& kwargs);

/// The table as a list of dicts (keyword, name, field, symbol, type, unit, range, low, high,
/// default, choices, description, cost, help): what a host builds its parameters from.
pybind11::list settingsTableAsList();

}  // namespace aniso::python
