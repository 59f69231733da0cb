#pragma once
// The names of an enumerated option, written once per enum as a table: the parser, the name of a
// value and the list of choices (the command line's and the bindings') all read the same table.

#include "vo2sim/InvalidParameter.h"

#include <cstddef>
#include <string>
#include <vector>

namespace vo2sim::detail {

template <class E>
struct OptionName {
    E value;
    const char* name;
};

template <class E, std::size_t N>
std::vector<std::string> listOptionNames(const OptionName<E> (&table)[N]) {
    std::vector<std::string> names;
    for (const auto& entry : table) names.emplace_back(entry.name);
    return names;
}

template <class E, std::size_t N>
E parseOptionName(const OptionName<E> (&table)[N], const std::string& name, const std::string& where,
                  const std::string& parameter) {
    std::string choices;
    for (const auto& entry : table) {
        if (name == entry.name) return entry.value;
        choices += (choices.empty() ? "" : ", ") + std::string(entry.name);
    }
    throw InvalidParameter(where, parameter, name, "expected one of " + choices);
}

template <class E, std::size_t N>
std::string getOptionName(const OptionName<E> (&table)[N], E value) {
    for (const auto& entry : table)
        if (entry.value == value) return entry.name;
    return "unknown";  // unreachable for a value of the enum: every enumerator is in its table
}

}  // namespace vo2sim::detail
