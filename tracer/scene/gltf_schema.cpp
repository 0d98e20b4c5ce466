// The glTF 2.0 schema as a table: one Schema per JSON schema file of the
// specification (glTF 2.0, schema folder) that hbig reads, and per object of
// the extensions it implements. Only what the schema says is checked here;
// index ranges, buffer sizes and the node graph are gltf_validate.cpp's.
#include "scene/gltf_schema.h"

#include "scene/scene.h"

#include "scene/gltf_json.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <exception>
#include <mutex>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace hbig {
namespace {

using namespace json;  // element, object, array, element_type and the helpers

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kAnyCount = std::numeric_limits<std::size_t>::max();
constexpr double kHalfPi = std::numbers::pi / 2.0;
constexpr double kIntLimit = double(std::numeric_limits<int>::max());
constexpr std::size_t kParallelItems = 4096;  ///< an array this long has its items checked in parallel

enum class Kind : unsigned char { Any, Object, Array, String, Integer, Number, Boolean };

struct Schema;
class Checker;

/// Where a value sits in the document: a chain of keys and indices on the
/// stack, spelled out ("nodes[3].extensions.KHR_lights_punctual") only for
/// a message.
struct Path {
    const Path* parent = nullptr;
    std::string_view key{};
    std::size_t index = 0;
    bool is_index = false;

    Path child(std::string_view k) const { return Path{this, k}; }
    Path item(std::size_t i) const { return Path{this, {}, i, true}; }

    std::string str() const
    {
        std::string s = parent ? parent->str() : std::string();
        if (is_index) return s + "[" + std::to_string(index) + "]";
        if (key.empty()) return s;
        return s.empty() ? std::string(key) : s + "." + std::string(key);
    }
};

/// An object's property: its key, its schema, whether it must be present.
struct Property {
    std::string_view key;
    const Schema* schema;
    bool required = false;
};

/// What a table cannot say (one property requiring another, and so on).
using Rule = void (*)(const object& o, const Path& path, const Checker& checker);

struct Schema {
    Kind kind = Kind::Any;
    double min = -kInf, max = kInf;           ///< numbers and integers
    bool min_exclusive = false, max_exclusive = false;
    std::vector<std::int64_t> int_values{};   ///< integers: the allowed values (an enum), when not empty
    std::vector<std::string_view> string_values{};  ///< strings: the same
    const Schema* items = nullptr;            ///< arrays
    std::size_t min_items = 0, max_items = kAnyCount;
    bool unique = false;
    std::vector<Property> properties{};       ///< objects: the known properties
    const Schema* values = nullptr;           ///< objects: every property that is not listed (attributes)
    std::vector<Property> extensions{};       ///< objects: the implemented extensions' objects
    Rule rule = nullptr;
};

std::string number_text(double v)
{
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

const char* kind_text(Kind k)
{
    switch (k) {
        case Kind::Object: return "an object";
        case Kind::Array: return "an array";
        case Kind::String: return "a string";
        case Kind::Integer: return "an integer";
        case Kind::Number: return "a number";
        case Kind::Boolean: return "a boolean";
        case Kind::Any: break;
    }
    return "a value";
}

bool is_integer(const element& v) { return v.type() == element_type::INT64 || v.type() == element_type::UINT64; }

/// The value of an element known to be a number (integers converted).
double number(const element& v) { return v.get_double().value_unsafe(); }

/// A key an object holds twice (what the first copy would hide), or null.
const std::string_view* repeated_key(const object& o, std::vector<std::string_view>& keys)
{
    keys.clear();
    for (const auto field : o) keys.push_back(field.key);
    if (keys.size() < 2) return nullptr;
    if (keys.size() <= 16) {
        for (std::size_t i = 1; i < keys.size(); ++i)
            for (std::size_t j = 0; j < i; ++j)
                if (keys[i] == keys[j]) return &keys[i];
        return nullptr;
    }
    std::sort(keys.begin(), keys.end());
    const auto it = std::adjacent_find(keys.begin(), keys.end());
    return it == keys.end() ? nullptr : &*it;
}

std::string twice(std::string_view key)
{
    return "has the key \"" + std::string(key) + "\" twice (glTF's JSON keys must be unique)";
}

class Checker {
public:
    explicit Checker(const std::string& name) : name_(name) {}

    [[noreturn]] void fail(const Path& path, const std::string& what) const
    {
        const std::string where = path.str();
        throw SceneError(name_ + ": " + (where.empty() ? std::string("the glTF JSON") : where) + ": " + what);
    }

    void check(const element& v, const Schema& s, const Path& path) const
    {
        if (s.kind == Kind::Any) return unique_keys(v, path);
        if (!has_kind(v, s.kind)) fail(path, std::string("must be ") + kind_text(s.kind));
        if (!s.int_values.empty() || !s.string_values.empty()) enumeration(v, s, path);
        if (s.kind == Kind::Integer || s.kind == Kind::Number) range(number(v), s, path);
        if (s.kind == Kind::Array) check_array(json::as_array(v), s, path);
        if (s.kind == Kind::Object) check_object(json::as_object(v), s, path);
        if (s.rule) s.rule(json::as_object(v), path, *this);
    }

private:
    static bool has_kind(const element& v, Kind k)
    {
        switch (k) {
            case Kind::Any: return true;
            case Kind::Object: return v.is_object();
            case Kind::Array: return v.is_array();
            case Kind::String: return v.is_string();
            case Kind::Boolean: return v.is_bool();
            case Kind::Number: return v.is_number() && std::isfinite(number(v));
            case Kind::Integer: return is_integer(v);  // as the validator, and tinygltf: 2.0 is not an integer
        }
        return false;
    }

    void enumeration(const element& v, const Schema& s, const Path& path) const
    {
        std::string list;
        if (v.is_int64()) {
            const std::int64_t x = v.get_int64().value_unsafe();
            for (std::int64_t allowed : s.int_values)
                if (x == allowed) return;
        }
        if (v.is_string()) {
            const std::string_view x = v.get_string().value_unsafe();
            for (std::string_view allowed : s.string_values)
                if (x == allowed) return;
        }
        for (std::int64_t allowed : s.int_values) list += (list.empty() ? "" : ", ") + std::to_string(allowed);
        for (std::string_view allowed : s.string_values) list += (list.empty() ? "" : ", ") + std::string(allowed);
        fail(path, "must be one of " + list + " (is " + simdjson::minify(v) + ")");
    }

    void range(double x, const Schema& s, const Path& path) const
    {
        const bool low = s.min_exclusive ? x <= s.min : x < s.min;
        const bool high = s.max_exclusive ? x >= s.max : x > s.max;
        if (!low && !high) return;
        // An interval where both ends mean something; an index's bound of
        // tinygltf's int is named alone.
        std::string want;
        if (s.min > -kInf && s.max < kIntLimit)
            want = "in " + std::string(s.min_exclusive ? "(" : "[") + number_text(s.min) + ", " + number_text(s.max) +
                   (s.max_exclusive ? ")" : "]");
        else if (low)
            want = (s.min_exclusive ? "> " : ">= ") + number_text(s.min);
        else
            want = (s.max_exclusive ? "< " : "<= ") + number_text(s.max);
        fail(path, "must be " + want + " (is " + number_text(x) + ")");
    }

    void check_array(const array& v, const Schema& s, const Path& path) const
    {
        const std::size_t n = v.size();
        const auto items = [](std::size_t k) { return std::to_string(k) + (k == 1 ? " item" : " items"); };
        if (s.min_items == s.max_items && n != s.min_items) fail(path, "must have " + items(s.min_items) + " (has " + std::to_string(n) + ")");
        if (n < s.min_items) fail(path, "must have at least " + items(s.min_items) + " (has " + std::to_string(n) + ")");
        if (n > s.max_items) fail(path, "must have at most " + items(s.max_items) + " (has " + std::to_string(n) + ")");
        if (s.items && !s.unique && n >= kParallelItems) return check_items_in_parallel(v, *s.items, path);
        // Uniqueness hashed (integers by value, anything else by its JSON
        // text): linear, as a scene's node list can hold a million lights.
        std::unordered_map<std::int64_t, std::size_t> seen_ints;
        std::unordered_map<std::string, std::size_t> seen_texts;
        if (s.unique) seen_ints.reserve(n);
        std::size_t i = 0;
        for (const element item : v) {
            if (s.items) check(item, *s.items, path.item(i));
            if (s.unique) {
                std::size_t first = i;
                std::string text;
                if (item.is_int64()) {
                    first = seen_ints.emplace(item.get_int64().value_unsafe(), i).first->second;
                    if (first != i) text = std::to_string(item.get_int64().value_unsafe());
                } else {
                    const auto it = seen_texts.emplace(simdjson::minify(item), i).first;
                    first = it->second;
                    text = it->first;
                }
                if (first != i)
                    fail(path, "items must be unique (" + text + " is at [" + std::to_string(first) + "] and [" +
                                   std::to_string(i) + "])");
            }
            ++i;
        }
    }

    /// The items of a long array (a million nodes or lights) in blocks on
    /// every thread. Each block stops at its first failure; the failure of
    /// the lowest index is thrown, the one the items checked in order meet.
    void check_items_in_parallel(const array& v, const Schema& items, const Path& path) const
    {
        std::vector<element> all;
        all.reserve(v.size());
        for (const element e : v) all.push_back(e);
        std::mutex mutex;
        std::size_t first = all.size();
        std::exception_ptr error;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, all.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
            const Checker local(name_);
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                try {
                    local.check(all[i], items, path.item(i));
                } catch (...) {
                    const std::lock_guard lock(mutex);
                    if (i < first) {
                        first = i;
                        error = std::current_exception();
                    }
                    return;
                }
            }
        });
        if (error) std::rethrow_exception(error);
    }

    void check_object(const object& v, const Schema& s, const Path& path) const
    {
        if (const std::string_view* key = repeated_key(v, keys_)) fail(path, twice(*key));
        std::uint64_t present = 0;  // bit k: properties[k] is there
        for (const auto field : v) {
            bool listed = false;
            for (std::size_t k = 0; k < s.properties.size(); ++k) {
                const Property& p = s.properties[k];
                if (p.key != field.key) continue;
                listed = true;
                present |= std::uint64_t(1) << k;
                check(field.value, *p.schema, path.child(p.key));
                break;
            }
            if (s.values && !listed) check(field.value, *s.values, path.child(field.key));
            if (field.key == "extensions") extensions(field.value, s, path.child(field.key));
            else if (!s.values && !listed) unique_keys(field.value, path.child(field.key));  // extras, unknown properties
        }
        for (std::size_t k = 0; k < s.properties.size(); ++k)
            if (s.properties[k].required && !(present >> k & 1)) fail(path.child(s.properties[k].key), "required but missing");
    }

    /// extension.schema.json: an object of objects, one per extension.
    void extensions(const element& v, const Schema& s, const Path& where) const
    {
        if (!v.is_object()) fail(where, "must be an object");
        const object o = json::as_object(v);
        if (const std::string_view* key = repeated_key(o, keys_))
            fail(where, twice(*key));
        for (const auto field : o) {
            if (!field.value.is_object()) fail(where.child(field.key), "must be an object");
            bool known = false;
            for (const Property& p : s.extensions)
                if (p.key == field.key) {
                    check(field.value, *p.schema, where.child(p.key));
                    known = true;
                }
            if (!known) unique_keys(field.value, where.child(field.key));
        }
    }

    /// glTF 2.0, JSON encoding: "Names (keys) within JSON objects MUST be
    /// unique", also where no schema looks (extras, unknown extensions).
    void unique_keys(const element& v, const Path& path) const
    {
        if (v.is_array()) {
            std::size_t i = 0;
            for (const element item : json::as_array(v)) unique_keys(item, path.item(i++));
        } else if (v.is_object()) {
            const object o = json::as_object(v);
            if (const std::string_view* key = repeated_key(o, keys_))
                fail(path, twice(*key));
            for (const auto field : o) unique_keys(field.value, path.child(field.key));
        }
    }

    const std::string& name_;
    mutable std::vector<std::string_view> keys_;  ///< repeated_key's scratch
};

/// o[key], known to be there.
element field(const object& o, std::string_view key) { return o.at_key(key).value_unsafe(); }
bool has(const object& o, std::string_view key) { return !o.at_key(key).error(); }

// --- leaves ------------------------------------------------------------------

const Schema kAny{};
const Schema kString{.kind = Kind::String};
const Schema kBoolean{.kind = Kind::Boolean};
const Schema kNumber{.kind = Kind::Number};
const Schema kUnit{.kind = Kind::Number, .min = 0.0, .max = 1.0};
const Schema kNonNegative{.kind = Kind::Number, .min = 0.0};
const Schema kPositive{.kind = Kind::Number, .min = 0.0, .min_exclusive = true};
const Schema kCount{.kind = Kind::Integer, .min = 1.0};
const Schema kOffset{.kind = Kind::Integer, .min = 0.0};
/// glTFid.schema.json: an index, at least 0 (and what tinygltf's int holds).
const Schema kId{.kind = Kind::Integer, .min = 0.0, .max = kIntLimit};
const Schema kIds{.kind = Kind::Array, .items = &kId, .min_items = 1, .unique = true};
const Schema kNumbers{.kind = Kind::Array, .items = &kNumber, .min_items = 1};
const Schema kStrings{.kind = Kind::Array, .items = &kString};
const Schema kRotationComponent{.kind = Kind::Number, .min = -1.0, .max = 1.0};

/// An array of exactly n numbers, each of item's range.
Schema numbers(std::size_t n, const Schema& item = kNumber)
{
    return {.kind = Kind::Array, .items = &item, .min_items = n, .max_items = n};
}

const Schema kNumber3 = numbers(3), kNumber16 = numbers(16);
const Schema kUnit3 = numbers(3, kUnit), kUnit4 = numbers(4, kUnit), kRotation = numbers(4, kRotationComponent);
const Schema kNonNegative3 = numbers(3, kNonNegative);

Schema integer_enum(std::vector<std::int64_t> values) { return {.kind = Kind::Integer, .int_values = std::move(values)}; }
Schema string_enum(std::vector<std::string_view> values) { return {.kind = Kind::String, .string_values = std::move(values)}; }

// --- textureInfo.schema.json and its material variants ------------------------

const Schema kTextureInfo{.kind = Kind::Object, .properties = {{"index", &kId, true}, {"texCoord", &kOffset}}};
const Schema kNormalTextureInfo{.kind = Kind::Object,
                                .properties = {{"index", &kId, true}, {"texCoord", &kOffset}, {"scale", &kNumber}}};
const Schema kOcclusionTextureInfo{.kind = Kind::Object,
                                   .properties = {{"index", &kId, true}, {"texCoord", &kOffset}, {"strength", &kUnit}}};

// --- material.schema.json ------------------------------------------------------

const Schema kPbr{.kind = Kind::Object,
                  .properties = {{"baseColorFactor", &kUnit4},
                                 {"baseColorTexture", &kTextureInfo},
                                 {"metallicFactor", &kUnit},
                                 {"roughnessFactor", &kUnit},
                                 {"metallicRoughnessTexture", &kTextureInfo}}};
const Schema kAlphaMode = string_enum({"OPAQUE", "MASK", "BLEND"});
const Schema kEmissiveStrength{.kind = Kind::Object, .properties = {{"emissiveStrength", &kNonNegative}}};
const Schema kSpecular{.kind = Kind::Object,
                       .properties = {{"specularFactor", &kUnit},
                                      {"specularTexture", &kTextureInfo},
                                      {"specularColorFactor", &kNonNegative3},
                                      {"specularColorTexture", &kTextureInfo}}};
/// KHR_materials_ior's ior: 1 or more, or 0 (the specular-glossiness
/// conversion's "infinite" ior; its schema's anyOf).
void ior_rule(const object& o, const Path& path, const Checker& c)
{
    if (!has(o, "ior")) return;
    const double ior = number(field(o, "ior"));
    if (!(ior == 0.0 || ior >= 1.0)) c.fail(path.child("ior"), "must be 0 or at least 1 (is " + number_text(ior) + ")");
}
const Schema kIor{.kind = Kind::Object, .properties = {{"ior", &kNonNegative}}, .rule = &ior_rule};
/// KHR_materials_unlit: an object with no properties of its own.
const Schema kUnlit{.kind = Kind::Object};
const Schema kTransmission{.kind = Kind::Object,
                           .properties = {{"transmissionFactor", &kUnit}, {"transmissionTexture", &kTextureInfo}}};
const Schema kVolume{.kind = Kind::Object,
                     .properties = {{"thicknessFactor", &kNonNegative},
                                    {"thicknessTexture", &kTextureInfo},
                                    {"attenuationDistance", &kPositive},
                                    {"attenuationColor", &kUnit3}}};
const Schema kClearcoat{.kind = Kind::Object,
                        .properties = {{"clearcoatFactor", &kUnit},
                                       {"clearcoatTexture", &kTextureInfo},
                                       {"clearcoatRoughnessFactor", &kUnit},
                                       {"clearcoatRoughnessTexture", &kTextureInfo},
                                       {"clearcoatNormalTexture", &kNormalTextureInfo}}};
const Schema kSheen{.kind = Kind::Object,
                    .properties = {{"sheenColorFactor", &kUnit3},
                                   {"sheenColorTexture", &kTextureInfo},
                                   {"sheenRoughnessFactor", &kUnit},
                                   {"sheenRoughnessTexture", &kTextureInfo}}};
const Schema kSpecularGlossiness{.kind = Kind::Object,
                                 .properties = {{"diffuseFactor", &kUnit4},
                                                {"diffuseTexture", &kTextureInfo},
                                                {"specularFactor", &kUnit3},
                                                {"glossinessFactor", &kUnit},
                                                {"specularGlossinessTexture", &kTextureInfo}}};
const Schema kMaterial{.kind = Kind::Object,
                       .properties = {{"name", &kString},
                                      {"pbrMetallicRoughness", &kPbr},
                                      {"normalTexture", &kNormalTextureInfo},
                                      {"occlusionTexture", &kOcclusionTextureInfo},
                                      {"emissiveTexture", &kTextureInfo},
                                      {"emissiveFactor", &kUnit3},
                                      {"alphaMode", &kAlphaMode},
                                      {"alphaCutoff", &kNonNegative},
                                      {"doubleSided", &kBoolean}},
                       .extensions = {{"KHR_materials_clearcoat", &kClearcoat},
                                      {"KHR_materials_emissive_strength", &kEmissiveStrength},
                                      {"KHR_materials_ior", &kIor},
                                      {"KHR_materials_pbrSpecularGlossiness", &kSpecularGlossiness},
                                      {"KHR_materials_sheen", &kSheen},
                                      {"KHR_materials_specular", &kSpecular},
                                      {"KHR_materials_transmission", &kTransmission},
                                      {"KHR_materials_unlit", &kUnlit},
                                      {"KHR_materials_volume", &kVolume}}};

// --- texture, image, sampler ------------------------------------------------

/// EXT_texture_webp, KHR_texture_basisu, MSFT_texture_dds: the texture's other source.
const Schema kImageSource{.kind = Kind::Object, .properties = {{"source", &kId}}};
const Schema kTexture{.kind = Kind::Object,
                      .properties = {{"name", &kString}, {"sampler", &kId}, {"source", &kId}},
                      .extensions = {{"EXT_texture_webp", &kImageSource},
                                     {"KHR_texture_basisu", &kImageSource},
                                     {"MSFT_texture_dds", &kImageSource}}};

void image_rule(const object& o, const Path& path, const Checker& c)
{
    const bool uri = has(o, "uri"), view = has(o, "bufferView");
    if (uri && view) c.fail(path, "has both uri and bufferView (one of them, not both)");
    if (!uri && !view) c.fail(path, "has neither uri nor bufferView (one of them is required)");
    if (view && !has(o, "mimeType")) c.fail(path.child("mimeType"), "required with bufferView but missing");
}

const Schema kImage{.kind = Kind::Object,
                    .properties = {{"name", &kString}, {"uri", &kString}, {"mimeType", &kString}, {"bufferView", &kId}},
                    .rule = &image_rule};
const Schema kMagFilter = integer_enum({9728, 9729});
const Schema kMinFilter = integer_enum({9728, 9729, 9984, 9985, 9986, 9987});
const Schema kWrap = integer_enum({33071, 33648, 10497});
const Schema kSampler{.kind = Kind::Object,
                      .properties = {{"name", &kString},
                                     {"magFilter", &kMagFilter},
                                     {"minFilter", &kMinFilter},
                                     {"wrapS", &kWrap},
                                     {"wrapT", &kWrap}}};

// --- mesh.schema.json, mesh.primitive.schema.json ------------------------------

const Schema kAttributes{.kind = Kind::Object, .values = &kId};
const Schema kTargets{.kind = Kind::Array, .items = &kAttributes, .min_items = 1};
const Schema kMode = integer_enum({0, 1, 2, 3, 4, 5, 6});
/// KHR_draco_mesh_compression: the compressed data's view and each
/// attribute's unique id in it (the rest is scene/gltf_compression.cpp's).
const Schema kDracoPrimitive{.kind = Kind::Object, .properties = {{"bufferView", &kId, true}, {"attributes", &kAttributes, true}}};
const Schema kPrimitive{.kind = Kind::Object,
                        .properties = {{"attributes", &kAttributes, true},
                                       {"indices", &kId},
                                       {"material", &kId},
                                       {"mode", &kMode},
                                       {"targets", &kTargets}},
                        .extensions = {{"KHR_draco_mesh_compression", &kDracoPrimitive}}};
const Schema kPrimitives{.kind = Kind::Array, .items = &kPrimitive, .min_items = 1};
const Schema kMesh{.kind = Kind::Object,
                   .properties = {{"name", &kString}, {"primitives", &kPrimitives, true}, {"weights", &kNumbers}}};

// --- accessor, bufferView, buffer ----------------------------------------------

const Schema kComponentType = integer_enum({5120, 5121, 5122, 5123, 5125, 5126});
const Schema kIndexComponentType = integer_enum({5121, 5123, 5125});
const Schema kAccessorType = string_enum({"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"});
const Schema kBounds{.kind = Kind::Array, .items = &kNumber, .min_items = 1, .max_items = 16};
const Schema kSparseIndices{.kind = Kind::Object,
                            .properties = {{"bufferView", &kId, true},
                                           {"byteOffset", &kOffset},
                                           {"componentType", &kIndexComponentType, true}}};
const Schema kSparseValues{.kind = Kind::Object, .properties = {{"bufferView", &kId, true}, {"byteOffset", &kOffset}}};
const Schema kSparse{.kind = Kind::Object,
                     .properties = {{"count", &kCount, true}, {"indices", &kSparseIndices, true}, {"values", &kSparseValues, true}}};
const Schema kAccessor{.kind = Kind::Object,
                       .properties = {{"name", &kString},
                                      {"bufferView", &kId},
                                      {"byteOffset", &kOffset},
                                      {"componentType", &kComponentType, true},
                                      {"normalized", &kBoolean},
                                      {"count", &kCount, true},
                                      {"type", &kAccessorType, true},
                                      {"max", &kBounds},
                                      {"min", &kBounds},
                                      {"sparse", &kSparse}}};
const Schema kStride{.kind = Kind::Integer, .min = 4.0, .max = 252.0};
const Schema kTarget = integer_enum({34962, 34963});
/// EXT_meshopt_compression's buffer view and buffer objects: the types; the
/// rules between the fields (strides by mode and filter, byteLength =
/// byteStride x count) are scene/gltf_compression.cpp's.
const Schema kMeshoptMode = string_enum({"ATTRIBUTES", "TRIANGLES", "INDICES"});
const Schema kMeshoptFilter = string_enum({"NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL"});
const Schema kMeshoptStride{.kind = Kind::Integer, .min = 1.0, .max = 256.0};
const Schema kMeshoptView{.kind = Kind::Object,
                          .properties = {{"buffer", &kId, true},
                                         {"byteOffset", &kOffset},
                                         {"byteLength", &kCount, true},
                                         {"byteStride", &kMeshoptStride, true},
                                         {"count", &kCount, true},
                                         {"mode", &kMeshoptMode, true},
                                         {"filter", &kMeshoptFilter}}};
const Schema kMeshoptBuffer{.kind = Kind::Object, .properties = {{"fallback", &kBoolean}}};
const Schema kBufferView{.kind = Kind::Object,
                         .properties = {{"name", &kString},
                                        {"buffer", &kId, true},
                                        {"byteOffset", &kOffset},
                                        {"byteLength", &kCount, true},
                                        {"byteStride", &kStride},
                                        {"target", &kTarget}},
                         .extensions = {{"EXT_meshopt_compression", &kMeshoptView}}};
const Schema kBuffer{.kind = Kind::Object,
                     .properties = {{"name", &kString}, {"uri", &kString}, {"byteLength", &kCount, true}},
                     .extensions = {{"EXT_meshopt_compression", &kMeshoptBuffer}}};

// --- node, scene, camera, skin, animation -------------------------------------

const Schema kNodeLight{.kind = Kind::Object, .properties = {{"light", &kId, true}}};
/// node.schema.json: "A node can have either a matrix or any combination of
/// translation/rotation/scale (TRS) properties" (the validator's
/// NODE_MATRIX_TRS; tinygltf would drop the TRS without a word).
void node_rule(const object& o, const Path& path, const Checker& c)
{
    if (!has(o, "matrix")) return;
    for (const char* key : {"translation", "rotation", "scale"})
        if (has(o, key)) c.fail(path.child(key), "not allowed with matrix (a node has a matrix or TRS, not both)");
}

const Schema kNode{.kind = Kind::Object,
                   .properties = {{"name", &kString},
                                  {"camera", &kId},
                                  {"children", &kIds},
                                  {"skin", &kId},
                                  {"matrix", &kNumber16},
                                  {"mesh", &kId},
                                  {"rotation", &kRotation},
                                  {"scale", &kNumber3},
                                  {"translation", &kNumber3},
                                  {"weights", &kNumbers}},
                   .extensions = {{"KHR_lights_punctual", &kNodeLight}},
                   .rule = &node_rule};
const Schema kScene{.kind = Kind::Object, .properties = {{"name", &kString}, {"nodes", &kIds}}};

const Schema kOrthographic{.kind = Kind::Object,
                           .properties = {{"xmag", &kNumber, true},
                                          {"ymag", &kNumber, true},
                                          {"zfar", &kPositive, true},
                                          {"znear", &kNonNegative, true}}};
const Schema kPerspective{.kind = Kind::Object,
                          .properties = {{"aspectRatio", &kPositive},
                                         {"yfov", &kPositive, true},
                                         // The schema says > 0 (absent: infinite), but tinygltf
                                         // 2.7 writes an infinite zfar as 0: allowed, as absent.
                                         {"zfar", &kNonNegative},
                                         {"znear", &kPositive, true}}};
const Schema kCameraType = string_enum({"perspective", "orthographic"});

void camera_rule(const object& o, const Path& path, const Checker& c)
{
    const std::string_view type = field(o, "type").get_string().value_unsafe();
    const std::string_view other = type == "perspective" ? "orthographic" : "perspective";
    if (!has(o, type)) c.fail(path.child(type), "required with type \"" + std::string(type) + "\" but missing");
    if (has(o, other)) c.fail(path.child(other), "not allowed with type \"" + std::string(type) + "\"");
}

const Schema kCamera{.kind = Kind::Object,
                     .properties = {{"name", &kString},
                                    {"type", &kCameraType, true},
                                    {"perspective", &kPerspective},
                                    {"orthographic", &kOrthographic}},
                     .rule = &camera_rule};
const Schema kSkin{.kind = Kind::Object,
                   .properties = {{"name", &kString}, {"inverseBindMatrices", &kId}, {"skeleton", &kId}, {"joints", &kIds, true}}};

// Animations are not played; their types are checked so that tinygltf reads
// nothing it would have to guess at.
const Schema kChannelTarget{.kind = Kind::Object, .properties = {{"node", &kId}, {"path", &kString, true}}};
const Schema kChannel{.kind = Kind::Object, .properties = {{"sampler", &kId, true}, {"target", &kChannelTarget, true}}};
const Schema kAnimationSampler{.kind = Kind::Object,
                               .properties = {{"input", &kId, true}, {"interpolation", &kString}, {"output", &kId, true}}};
const Schema kChannels{.kind = Kind::Array, .items = &kChannel, .min_items = 1};
const Schema kAnimationSamplers{.kind = Kind::Array, .items = &kAnimationSampler, .min_items = 1};
const Schema kAnimation{.kind = Kind::Object,
                        .properties = {{"name", &kString}, {"channels", &kChannels, true}, {"samplers", &kAnimationSamplers, true}}};

// --- KHR_lights_punctual ----------------------------------------------------

const Schema kInnerCone{.kind = Kind::Number, .min = 0.0, .max = kHalfPi, .max_exclusive = true};
const Schema kOuterCone{.kind = Kind::Number, .min = 0.0, .max = kHalfPi, .min_exclusive = true};
const Schema kSpot{.kind = Kind::Object, .properties = {{"innerConeAngle", &kInnerCone}, {"outerConeAngle", &kOuterCone}}};
const Schema kLightType = string_enum({"directional", "point", "spot"});
/// The extension's README: "When a light's type is spot, the spot property
/// on the light is required."
void light_rule(const object& o, const Path& path, const Checker& c)
{
    if (field(o, "type").get_string().value_unsafe() == "spot" && !has(o, "spot"))
        c.fail(path.child("spot"), "required with type \"spot\" but missing");
}

const Schema kLight{.kind = Kind::Object,
                    .properties = {{"name", &kString},
                                   {"color", &kUnit3},
                                   {"intensity", &kNonNegative},
                                   {"type", &kLightType, true},
                                   {"range", &kPositive},
                                   {"spot", &kSpot}},
                    .rule = &light_rule};
const Schema kLights{.kind = Kind::Array, .items = &kLight, .min_items = 1};
const Schema kLightsPunctual{.kind = Kind::Object, .properties = {{"lights", &kLights, true}}};

// --- asset.schema.json, glTF.schema.json --------------------------------------

void asset_rule(const object& o, const Path& path, const Checker& c)
{
    for (const char* key : {"version", "minVersion"}) {
        if (!has(o, key)) continue;
        const std::string v(field(o, key).get_string().value_unsafe());
        const std::size_t dot = v.find('.');
        const auto digits = [](std::string_view s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string_view::npos; };
        if (dot == std::string::npos || !digits(std::string_view(v).substr(0, dot)) || !digits(std::string_view(v).substr(dot + 1)))
            c.fail(path.child(key), "must be MAJOR.MINOR (is \"" + v + "\")");
    }
    const std::string v(field(o, "version").get_string().value_unsafe());
    if (v.substr(0, v.find('.')) != "2") c.fail(path.child("version"), "glTF " + v + " is not glTF 2 (only 2.x is read)");
}

const Schema kAsset{.kind = Kind::Object,
                    .properties = {{"copyright", &kString}, {"generator", &kString}, {"version", &kString, true}, {"minVersion", &kString}},
                    .rule = &asset_rule};

const Schema kAccessors{.kind = Kind::Array, .items = &kAccessor};
const Schema kAnimations{.kind = Kind::Array, .items = &kAnimation};
const Schema kBuffers{.kind = Kind::Array, .items = &kBuffer};
const Schema kBufferViews{.kind = Kind::Array, .items = &kBufferView};
const Schema kCameras{.kind = Kind::Array, .items = &kCamera};
const Schema kImages{.kind = Kind::Array, .items = &kImage};
const Schema kMaterials{.kind = Kind::Array, .items = &kMaterial};
const Schema kMeshes{.kind = Kind::Array, .items = &kMesh};
const Schema kNodes{.kind = Kind::Array, .items = &kNode};
const Schema kSamplers{.kind = Kind::Array, .items = &kSampler};
const Schema kScenes{.kind = Kind::Array, .items = &kScene};
const Schema kSkins{.kind = Kind::Array, .items = &kSkin};
const Schema kTextures{.kind = Kind::Array, .items = &kTexture};

const Schema kRoot{.kind = Kind::Object,
                   .properties = {{"extensionsUsed", &kStrings},
                                  {"extensionsRequired", &kStrings},
                                  {"accessors", &kAccessors},
                                  {"animations", &kAnimations},
                                  {"asset", &kAsset, true},
                                  {"buffers", &kBuffers},
                                  {"bufferViews", &kBufferViews},
                                  {"cameras", &kCameras},
                                  {"images", &kImages},
                                  {"materials", &kMaterials},
                                  {"meshes", &kMeshes},
                                  {"nodes", &kNodes},
                                  {"samplers", &kSamplers},
                                  {"scene", &kId},
                                  {"scenes", &kScenes},
                                  {"skins", &kSkins},
                                  {"textures", &kTextures}},
                   .extensions = {{"KHR_lights_punctual", &kLightsPunctual}}};

}  // namespace

void check_gltf_schema(const element& doc, const std::string& name) { Checker(name).check(doc, kRoot, Path{}); }

}  // namespace hbig
