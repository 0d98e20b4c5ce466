// scene/gltf_json.h - small helpers over simdjson's DOM, the one parse of a
// glTF document (for the .cpp files of scene/ that read it).
#pragma once

#include <simdjson.h>

#include <optional>
#include <string_view>
#include <vector>

namespace hbig::json {

using simdjson::dom::array;
using simdjson::dom::element;
using simdjson::dom::element_type;
using simdjson::dom::object;

/// e as an object or array, by value: a range-for over
/// `e.get_object().value_unsafe()` would iterate a dangling temporary.
inline simdjson::dom::object as_object(const element& e) { return e.get_object().value_unsafe(); }
inline simdjson::dom::array as_array(const element& e) { return e.get_array().value_unsafe(); }

/// o[key] when o is an object that has it.
inline std::optional<element> member(const element& o, std::string_view key)
{
    const auto r = o[key];
    if (r.error()) return std::nullopt;
    return r.value_unsafe();
}

/// The items of doc[key] when it is an array, for random access (simdjson's
/// arrays are lists).
inline std::vector<element> items(const element& doc, std::string_view key)
{
    std::vector<element> out;
    const std::optional<element> a = member(doc, key);
    if (!a || !a->is_array()) return out;
    const simdjson::dom::array list = as_array(*a);
    out.reserve(list.size());
    for (const element e : list) out.push_back(e);
    return out;
}

}  // namespace hbig::json
