#include "scene/gltf_nodes.h"

#include "scene/decal.h"

#include "util/prefault.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "scene/gltf_json.h"
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace hbig {
namespace {

using namespace json;  // element, object, array, element_type and the helpers

/// tinygltf's ParseJsonAsValue: integers as int (wrapping as its cast
/// does), null and empty arrays or objects as no value, their entries
/// dropped.
tinygltf::Value to_value(const element& e)
{
    switch (e.type()) {
        case element_type::OBJECT: {
            tinygltf::Value::Object o;
            for (const auto field : json::as_object(e)) {
                tinygltf::Value v = to_value(field.value);
                if (v.Type() != tinygltf::NULL_TYPE) o.emplace(std::string(field.key), std::move(v));
            }
            return o.empty() ? tinygltf::Value() : tinygltf::Value(std::move(o));
        }
        case element_type::ARRAY: {
            tinygltf::Value::Array a;
            const array items = json::as_array(e);
            a.reserve(items.size());
            for (const element item : items) {
                tinygltf::Value v = to_value(item);
                if (v.Type() != tinygltf::NULL_TYPE) a.push_back(std::move(v));
            }
            return a.empty() ? tinygltf::Value() : tinygltf::Value(std::move(a));
        }
        case element_type::STRING: return tinygltf::Value(std::string(e.get_string().value_unsafe()));
        case element_type::BOOL: return tinygltf::Value(e.get_bool().value_unsafe());
        case element_type::INT64: return tinygltf::Value(static_cast<int>(e.get_int64().value_unsafe()));
        case element_type::UINT64: return tinygltf::Value(static_cast<int>(static_cast<std::int64_t>(e.get_uint64().value_unsafe())));
        case element_type::DOUBLE: return tinygltf::Value(e.get_double().value_unsafe());
        case element_type::NULL_VALUE: break;
    }
    return tinygltf::Value();
}

/// tinygltf's ParseExtensionsProperty: each object-valued member, an empty
/// one kept as an empty object.
void read_extensions(const element& e, tinygltf::ExtensionMap& out)
{
    if (!e.is_object()) return;
    for (const auto field : json::as_object(e)) {
        if (!field.value.is_object()) continue;
        tinygltf::Value v = to_value(field.value);
        out[std::string(field.key)] = v.Type() == tinygltf::NULL_TYPE ? tinygltf::Value(tinygltf::Value::Object{}) : std::move(v);
    }
}

int to_int(const element& e) { return static_cast<int>(e.get_int64().value_unsafe()); }
double to_double(const element& e) { return e.get_double().value_unsafe(); }

template <class T, class F>
void read_array(const element& e, std::vector<T>& out, F item)
{
    const array a = json::as_array(e);
    out.reserve(a.size());
    for (const element x : a) out.push_back(item(x));
}

void read_node(const object& o, tinygltf::Node& n)
{
    bool matrix = false;
    std::optional<element> rotation, scale, translation;
    for (const auto field : o) {
        const std::string_view k = field.key;
        const element& v = field.value;
        if (k == "name") n.name = std::string(v.get_string().value_unsafe());
        else if (k == "skin") n.skin = to_int(v);
        else if (k == "camera") n.camera = to_int(v);
        else if (k == "mesh") n.mesh = to_int(v);
        else if (k == "matrix") { read_array(v, n.matrix, to_double); matrix = true; }
        else if (k == "rotation") rotation = v;
        else if (k == "scale") scale = v;
        else if (k == "translation") translation = v;
        else if (k == "children") read_array(v, n.children, to_int);
        else if (k == "weights") read_array(v, n.weights, to_double);
        else if (k == "extensions") read_extensions(v, n.extensions);
        else if (k == "extras") n.extras = to_value(v);
    }
    // As tinygltf: a matrix wins over rotation, scale and translation.
    if (matrix) return;
    if (rotation) read_array(*rotation, n.rotation, to_double);
    if (scale) read_array(*scale, n.scale, to_double);
    if (translation) read_array(*translation, n.translation, to_double);
}

void read_light(const object& o, tinygltf::Light& l)
{
    for (const auto field : o) {
        const std::string_view k = field.key;
        const element& v = field.value;
        if (k == "type") l.type = std::string(v.get_string().value_unsafe());
        else if (k == "name") l.name = std::string(v.get_string().value_unsafe());
        else if (k == "color") read_array(v, l.color, to_double);
        else if (k == "range") l.range = to_double(v);
        else if (k == "intensity") l.intensity = to_double(v);
        else if (k == "extensions") read_extensions(v, l.extensions);
        else if (k == "extras") l.extras = to_value(v);
    }
    if (l.type != "spot") return;  // tinygltf reads spot only for a spot light
    const auto spot = o.at_key("spot");
    if (spot.error() || !spot.value_unsafe().is_object()) return;
    for (const auto field : json::as_object(spot.value_unsafe())) {
        if (field.key == "innerConeAngle") l.spot.innerConeAngle = to_double(field.value);
        else if (field.key == "outerConeAngle") l.spot.outerConeAngle = to_double(field.value);
        else if (field.key == "extensions") read_extensions(field.value, l.spot.extensions);
        else if (field.key == "extras") l.spot.extras = to_value(field.value);
    }
}

void read_scene(const object& o, tinygltf::Scene& s)
{
    for (const auto field : o) {
        if (field.key == "nodes") read_array(field.value, s.nodes, to_int);
        else if (field.key == "name") s.name = std::string(field.value.get_string().value_unsafe());
        else if (field.key == "extensions") read_extensions(field.value, s.extensions);
        else if (field.key == "extras") s.extras = to_value(field.value);
    }
}

/// tinygltf's ParseAnimation, except that a channel target without `node`
/// (KHR_animation_pointer's) is read with target_node -1 instead of failing.
void read_animation(const object& o, tinygltf::Animation& a)
{
    for (const auto field : o) {
        const std::string_view k = field.key;
        const element& v = field.value;
        if (k == "name") a.name = std::string(v.get_string().value_unsafe());
        else if (k == "extensions") read_extensions(v, a.extensions);
        else if (k == "extras") a.extras = to_value(v);
        else if (k == "channels" && v.is_array()) {
            for (const element c : json::as_array(v)) {
                if (!c.is_object()) continue;
                tinygltf::AnimationChannel ch;
                for (const auto f : json::as_object(c)) {
                    if (f.key == "sampler") ch.sampler = to_int(f.value);
                    else if (f.key == "extensions") read_extensions(f.value, ch.extensions);
                    else if (f.key == "extras") ch.extras = to_value(f.value);
                    else if (f.key == "target" && f.value.is_object())
                        for (const auto t : json::as_object(f.value)) {
                            if (t.key == "node") ch.target_node = to_int(t.value);
                            else if (t.key == "path") ch.target_path = std::string(t.value.get_string().value_unsafe());
                            else if (t.key == "extensions") read_extensions(t.value, ch.target_extensions);
                        }
                }
                a.channels.push_back(std::move(ch));
            }
        } else if (k == "samplers" && v.is_array()) {
            for (const element e : json::as_array(v)) {
                if (!e.is_object()) continue;
                tinygltf::AnimationSampler s;
                s.interpolation = "LINEAR";
                for (const auto f : json::as_object(e)) {
                    if (f.key == "input") s.input = to_int(f.value);
                    else if (f.key == "output") s.output = to_int(f.value);
                    else if (f.key == "interpolation") s.interpolation = std::string(f.value.get_string().value_unsafe());
                    else if (f.key == "extensions") read_extensions(f.value, s.extensions);
                    else if (f.key == "extras") s.extras = to_value(f.value);
                }
                a.samplers.push_back(std::move(s));
            }
        }
    }
}

/// The objects of an array, for random access (simdjson's arrays are lists).
std::vector<object> objects(const simdjson::simdjson_result<element>& e)
{
    std::vector<object> out;
    if (e.error() || !e.value_unsafe().is_array()) return out;
    const array a = json::as_array(e.value_unsafe());
    out.reserve(a.size());
    for (const element x : a)
        if (x.is_object()) out.push_back(json::as_object(x));
    return out;
}

/// out[i] = read(in[i]) over blocks of threads: the objects are independent.
template <class T, class F>
void read_all(const std::vector<object>& in, std::vector<T>& out, F read)
{
    reserve_prefaulted(out, in.size());  // 456 bytes a node, 648 a light
    out.resize(in.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, in.size(), 2048), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) read(in[i], out[i]);
    });
}

simdjson::simdjson_result<element> lights_of(const element& doc)
{
    return doc["extensions"]["KHR_lights_punctual"]["lights"];
}

// --- the converter's table -------------------------------------------------------

/// Up to n numbers of a checked array, into out; how many it has.
std::size_t read_numbers(const element& e, double* out, std::size_t n)
{
    std::size_t k = 0;
    for (const element x : json::as_array(e)) {
        if (k < n) out[k] = to_double(x);
        ++k;
    }
    return k;
}

void read_table_node(const object& o, GltfNode& n)
{
    double matrix[16], t[3], r[4], sc[3];
    std::size_t nm = 0, nt = 0, nr = 0, ns = 0;
    for (const auto field : o) {
        const std::string_view k = field.key;
        const element& v = field.value;
        if (k == "name") n.name = v.get_string().value_unsafe();
        else if (k == "skin") n.skin = to_int(v);
        else if (k == "camera") n.camera = to_int(v);
        else if (k == "mesh") n.mesh = to_int(v);
        else if (k == "matrix") nm = read_numbers(v, matrix, 16);
        else if (k == "rotation") nr = read_numbers(v, r, 4);
        else if (k == "scale") ns = read_numbers(v, sc, 3);
        else if (k == "translation") nt = read_numbers(v, t, 3);
        else if (k == "children") read_array(v, n.children, to_int);
        else if (k == "weights") read_array(v, n.weights, to_double);
        else if (k == "extensions" && v.is_object()) {
            for (const auto ext : json::as_object(v)) {
                if (ext.key == "KHR_lights_punctual") n.light = to_int(ext.value["light"].value_unsafe());
                else if (ext.key == kDecalExtension) n.decal = ext.value;  // the schema: an object
            }
        }
    }
    // The schema allows a matrix or TRS, each of its exact length.
    if (nm == 16) {
        n.local = glm::make_mat4(matrix);  // column-major, as glTF
        return;
    }
    if (nt == 3) n.local = glm::translate(n.local, glm::dvec3(t[0], t[1], t[2]));
    if (nr == 4) n.local *= glm::mat4_cast(glm::dquat(r[3], r[0], r[1], r[2]));
    if (ns == 3) n.local = glm::scale(n.local, glm::dvec3(sc[0], sc[1], sc[2]));
}

void read_table_light(const object& o, GltfLight& l)
{
    for (const auto field : o) {
        const std::string_view k = field.key;
        const element& v = field.value;
        if (k == "type") l.type = v.get_string().value_unsafe();
        else if (k == "name") l.name = v.get_string().value_unsafe();
        else if (k == "color") l.colors = read_numbers(v, &l.color.x, 3);
        else if (k == "range") l.range = to_double(v);
        else if (k == "intensity") l.intensity = to_double(v);
        else if (k == "spot" && v.is_object()) {
            for (const auto f : json::as_object(v)) {
                if (f.key == "innerConeAngle") l.inner_cone = to_double(f.value);
                else if (f.key == "outerConeAngle") l.outer_cone = to_double(f.value);
            }
        }
    }
}

// --- writing -----------------------------------------------------------------

/// A JSON object's text, member by member (the comma placed by the writer).
class ObjectWriter {
public:
    explicit ObjectWriter(std::string& out) : out_(out) { out_ += '{'; }
    ~ObjectWriter() { out_ += '}'; }

    std::string& key(std::string_view k)
    {
        if (any_) out_ += ',';
        any_ = true;
        append_json_string(out_, k);
        out_ += ':';
        return out_;
    }

private:
    std::string& out_;
    bool any_ = false;
};

void append_number(std::string& out, double v)
{
    if (!std::isfinite(v)) {  // as nlohmann writes it
        out += "null";
        return;
    }
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back as v
    out.append(buf, r.ptr);
}

void append_number(std::string& out, int v)
{
    char buf[16];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

template <class T>
void append_numbers(std::string& out, const std::vector<T>& v)
{
    out += '[';
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (i) out += ',';
        append_number(out, v[i]);
    }
    out += ']';
}

/// tinygltf's ValueToJson: false (nothing written) for no value or binary.
bool append_value(std::string& out, const tinygltf::Value& v)
{
    switch (v.Type()) {
        case tinygltf::REAL_TYPE: append_number(out, v.Get<double>()); return true;
        case tinygltf::INT_TYPE: append_number(out, v.Get<int>()); return true;
        case tinygltf::BOOL_TYPE: out += v.Get<bool>() ? "true" : "false"; return true;
        case tinygltf::STRING_TYPE: append_json_string(out, v.Get<std::string>()); return true;
        case tinygltf::ARRAY_TYPE: {
            out += '[';
            bool any = false;
            for (const tinygltf::Value& item : v.Get<tinygltf::Value::Array>()) {
                const std::size_t mark = out.size();
                if (any) out += ',';
                if (append_value(out, item)) any = true;
                else out.resize(mark);
            }
            out += ']';
            return true;
        }
        case tinygltf::OBJECT_TYPE: {
            ObjectWriter o(out);
            for (const auto& [key, item] : v.Get<tinygltf::Value::Object>()) {
                if (item.Type() == tinygltf::NULL_TYPE || item.Type() == tinygltf::BINARY_TYPE) continue;
                append_value(o.key(key), item);
            }
            return true;
        }
        default: return false;
    }
}

/// tinygltf's SerializeExtensionMap: every extension, an empty one as {}.
void append_extensions(ObjectWriter& o, const tinygltf::ExtensionMap& extensions)
{
    if (extensions.empty()) return;
    std::string& out = o.key("extensions");
    ObjectWriter e(out);
    for (const auto& [name, value] : extensions) {
        std::string& at = e.key(name);
        const std::size_t mark = at.size();
        if (!append_value(at, value)) {
            at.resize(mark);
            at += "{}";
        }
    }
}

void append_extras(ObjectWriter& o, const tinygltf::Value& extras)
{
    if (extras.Type() == tinygltf::NULL_TYPE || extras.Type() == tinygltf::BINARY_TYPE) return;
    append_value(o.key("extras"), extras);
}

void append_node(std::string& out, const tinygltf::Node& n)
{
    ObjectWriter o(out);
    if (!n.translation.empty()) append_numbers(o.key("translation"), n.translation);
    if (!n.rotation.empty()) append_numbers(o.key("rotation"), n.rotation);
    if (!n.scale.empty()) append_numbers(o.key("scale"), n.scale);
    if (!n.matrix.empty()) append_numbers(o.key("matrix"), n.matrix);
    if (n.mesh != -1) append_number(o.key("mesh"), n.mesh);
    if (n.skin != -1) append_number(o.key("skin"), n.skin);
    if (n.camera != -1) append_number(o.key("camera"), n.camera);
    if (!n.weights.empty()) append_numbers(o.key("weights"), n.weights);
    append_extras(o, n.extras);
    append_extensions(o, n.extensions);
    if (!n.name.empty()) append_json_string(o.key("name"), n.name);
    if (!n.children.empty()) append_numbers(o.key("children"), n.children);
}

void append_scene(std::string& out, const tinygltf::Scene& s)
{
    ObjectWriter o(out);
    if (!s.nodes.empty()) append_numbers(o.key("nodes"), s.nodes);
    if (!s.name.empty()) append_json_string(o.key("name"), s.name);
    append_extras(o, s.extras);
    append_extensions(o, s.extensions);
}

void append_light(std::string& out, const tinygltf::Light& l)
{
    ObjectWriter o(out);
    if (!l.name.empty()) append_json_string(o.key("name"), l.name);
    append_number(o.key("intensity"), l.intensity);
    if (l.range > 0.0) append_number(o.key("range"), l.range);
    if (!l.color.empty()) append_numbers(o.key("color"), l.color);
    append_json_string(o.key("type"), l.type);
    if (l.type == "spot") {
        ObjectWriter spot(o.key("spot"));
        append_number(spot.key("innerConeAngle"), l.spot.innerConeAngle);
        append_number(spot.key("outerConeAngle"), l.spot.outerConeAngle);
        append_extensions(spot, l.spot.extensions);
        append_extras(spot, l.spot.extras);
    }
    append_extensions(o, l.extensions);
    append_extras(o, l.extras);
}

/// `"key":[items]`, one item a line when pretty.
template <class T, class F>
void append_array(std::string& out, std::string_view key, const std::vector<T>& items, bool pretty, F item)
{
    if (items.empty()) return;
    if (out.size() > 1 && out.back() != '{') out += ',';
    if (pretty) out += "\n  ";
    append_json_string(out, key);
    out += pretty ? ": [" : ":[";
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (i) out += ',';
        if (pretty) out += "\n    ";
        item(out, items[i]);
    }
    if (pretty) out += "\n  ";
    out += ']';
}

}  // namespace

void append_nodes_json(std::string& out, const tinygltf::Model& model, bool pretty)
{
    out.reserve(out.size() + model.nodes.size() * 160 + model.scenes.size() * 64);
    append_array(out, "nodes", model.nodes, pretty, append_node);
    append_array(out, "scenes", model.scenes, pretty, append_scene);
}

void append_lights_json(std::string& out, const tinygltf::Model& model, bool pretty)
{
    out.reserve(out.size() + model.lights.size() * 160);
    append_array(out, "lights", model.lights, pretty, append_light);
}

void append_json_string(std::string& out, std::string_view s)
{
    static constexpr char kHex[] = "0123456789abcdef";
    out += '"';
    for (const char c : s) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (u < 0x20) {
            out += "\\u00";
            out += kHex[u >> 4];
            out += kHex[u & 15];
        } else {
            out += c;
        }
    }
    out += '"';
}

std::string gltf_without_nodes(const element& doc, const TinygltfStandIns& stand_ins)
{
    std::string out = "{";
    const auto member = [&](std::string_view key, const std::string& value) {
        if (out.size() > 1) out += ',';
        append_json_string(out, key);
        out += ':';
        out += value;
    };
    const bool any = stand_ins.any();
    for (const auto field : json::as_object(doc)) {
        // Animations too: tinygltf refuses a channel without target.node,
        // which KHR_animation_pointer's are (scene/gltf_animation.h reads them).
        if (field.key == "nodes" || field.key == "scenes" || field.key == "animations") continue;
        if (any && (field.key == "buffers" || field.key == "accessors") && field.value.is_array()) {
            std::string list = "[";
            std::size_t i = 0;
            for (const element e : json::as_array(field.value)) {
                if (i > 0) list += ',';
                std::string item = simdjson::minify(e);
                if (field.key == "buffers" && i < stand_ins.buffers.size() && stand_ins.buffers[i]) {
                    item = meshopt_placeholder_json();
                } else if (field.key == "accessors" && i < stand_ins.index_views.size() && stand_ins.index_views[i] >= 0 && e.is_object()) {
                    item = "{\"bufferView\":" + std::to_string(stand_ins.index_views[i]) + (item.size() > 2 ? "," : "") + item.substr(1);
                }
                list += item;
                ++i;
            }
            member(field.key, list + "]");
            continue;
        }
        if (field.key != "extensions" || !field.value.is_object()) {
            member(field.key, simdjson::minify(field.value));
            continue;
        }
        std::string extensions = "{";
        for (const auto ext : json::as_object(field.value)) {
            std::string value;
            if (ext.key == "KHR_lights_punctual" && ext.value.is_object()) {
                value = "{";
                for (const auto f : json::as_object(ext.value)) {
                    if (f.key == "lights") continue;
                    if (value.size() > 1) value += ',';
                    append_json_string(value, f.key);
                    value += ':' + simdjson::minify(f.value);
                }
                if (value.size() == 1) continue;  // nothing but the lights
                value += '}';
            } else {
                value = simdjson::minify(ext.value);
            }
            if (extensions.size() > 1) extensions += ',';
            append_json_string(extensions, ext.key);
            extensions += ':' + value;
        }
        member(field.key, extensions + "}");
    }
    return out + "}";
}

GltfNodes read_gltf_node_table(const element& doc)
{
    GltfNodes t;
    read_all(objects(doc["nodes"]), t.nodes, read_table_node);
    read_all(objects(lights_of(doc)), t.lights, read_table_light);
    read_all(objects(doc["scenes"]), t.scenes, [](const object& o, std::vector<int>& roots) {
        if (const auto nodes = o["nodes"]; !nodes.error()) read_array(nodes.value_unsafe(), roots, to_int);
    });
    return t;
}

tinygltf::Value gltf_value(const element& e) { return to_value(e); }

void read_gltf_nodes(const element& doc, tinygltf::Model& model)
{
    read_all(objects(doc["nodes"]), model.nodes, read_node);
    read_all(objects(lights_of(doc)), model.lights, read_light);
    read_all(objects(doc["scenes"]), model.scenes, read_scene);
    read_all(objects(doc["animations"]), model.animations, read_animation);
}

}  // namespace hbig
