#include "PythonSettings.h"

#include <cctype>
#include <cmath>
#include <limits>

namespace py = pybind11;

namespace aniso::python {

std::string keywordOf(const SettingDescriptor& d) {
    if (std::string(d.field) == "particleRadius") return "radius";
    std::string out;
    for (const char c : std::string(d.name)) {
        if (std::isupper(static_cast<unsigned char>(c))) {
            out += '_';
            out += char(std::tolower(static_cast<unsigned char>(c)));
        } else {
            out += c;
        }
    }
    return out;
}

std::string keywordMessage(const SettingError& e) {
    const SettingDescriptor* d = findSetting(e.setting);
    return e.named(d ? keywordOf(*d) : e.setting);
}

namespace {

const SettingDescriptor* settingOfKeyword(const std::string& keyword) {
    for (const SettingDescriptor& d : settingsTable())
        if (keywordOf(d) == keyword) return &d;
    return nullptr;
}

std::string keywordList() {
    std::string names;
    for (const SettingDescriptor& d : settingsTable()) names += (names.empty() ? "" : ", ") + keywordOf(d);
    return names;
}

void setFromPython(const SettingDescriptor& d, SurfaceSettings& s, const py::handle& value) {
    if (value.is_none()) {
        if (d.type != SettingType::Real || !d.unset)
            throw SettingError(d.field, "", " None: must be given (it has no 'not given' meaning)");
        s.*d.real = std::numeric_limits<double>::quiet_NaN();
    } else if (py::isinstance<py::str>(value)) {
        setSettingFromText(d, s, value.cast<std::string>());
    } else if (py::isinstance<py::bool_>(value)) {
        throw SettingError(d.field, "", " " + py::repr(value).cast<std::string>() + ": expected a number, not a bool");
    } else if (d.type == SettingType::Integer && py::isinstance<py::int_>(value)) {
        // Whole numbers beyond double's 2^53 would round: check against int's range first.
        const long long n = value.cast<long long>();
        setSettingFromNumber(d, s, (n > std::numeric_limits<int>::max() || n < std::numeric_limits<int>::min())
                                       ? std::copysign(std::numeric_limits<double>::max(), double(n))
                                       : double(n));
    } else {
        const double number = PyFloat_AsDouble(value.ptr());  // ints, floats, numpy scalars
        if (number == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            throw SettingError(d.field, "", " " + py::repr(value).cast<std::string>() + ": expected a number");
        }
        setSettingFromNumber(d, s, number);
    }
}

}  // namespace

SurfaceSettings settingsFromKeywords(const py::dict& kwargs) {
    SurfaceSettings s;
    try {
        for (const auto& [key, value] : kwargs) {
            const std::string keyword = py::str(key).cast<std::string>();
            const SettingDescriptor* d = settingOfKeyword(keyword);
            if (!d) throw py::type_error("reconstruct() got an unexpected keyword argument '" + keyword +
                                         "' (settings: " + keywordList() + ")");
            setFromPython(*d, s, value);
        }
        validateSettings(s);
    } catch (const SettingError& e) {
        throw py::value_error(keywordMessage(e));
    }
    return s;
}

py::list settingsTableAsList() {
    static const char* const kTypes[] = {"real", "integer", "length", "choice"};
    py::list rows;
    const SurfaceSettings defaults;
    for (const SettingDescriptor& d : settingsTable()) {
        py::dict row;
        row["keyword"] = keywordOf(d);
        row["name"] = d.name;
        row["field"] = d.field;
        row["symbol"] = d.symbol;
        row["type"] = kTypes[static_cast<int>(d.type)];
        row["unit"] = d.unit;
        row["range"] = d.range.text();
        const bool hasLow = d.range.kind != SettingRange::Kind::Any;
        const bool hasHigh = d.range.kind == SettingRange::Kind::Closed || d.range.kind == SettingRange::Kind::Open;
        row["low"] = hasLow ? py::object(py::float_(d.range.low)) : py::object(py::none());
        row["high"] = hasHigh ? py::object(py::float_(d.range.high)) : py::object(py::none());
        row["low_inclusive"] = d.range.kind == SettingRange::Kind::AtLeast || d.range.kind == SettingRange::Kind::Closed;
        row["high_inclusive"] = d.range.kind == SettingRange::Kind::Closed;
        switch (d.type) {
            case SettingType::Real: {
                const double value = defaults.*d.real;
                row["default"] = std::isnan(value) ? py::object(py::none()) : py::object(py::float_(value));
                break;
            }
            case SettingType::Integer: row["default"] = defaults.*d.integer; break;
            case SettingType::Length: row["default"] = (defaults.*d.length).str(); break;
            case SettingType::Choice: row["default"] = settingValueText(d, defaults); break;
        }
        py::list choices;
        for (const char* name : d.choices.names) choices.append(name);
        row["choices"] = choices;
        row["default_text"] = settingDefaultText(d);
        row["description"] = d.description;
        row["cost"] = d.cost;
        row["help"] = settingHelp(d);
        rows.append(row);
    }
    return rows;
}

}  // namespace aniso::python
