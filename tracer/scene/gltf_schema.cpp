// The glTF 2.0 schema as a table: one Schema per JSON schema file of the
// specification (glTF 2.0, schema folder) that hbig reads, and per object of
// the extensions it implements. Only what the schema says is checked here;
// index ranges, buffer sizes and the node graph are gltf_validate.cpp's.
#include "scene/gltf_schema.h"

#include "scene/scene.h"

#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace hbig {
namespace {

using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kAnyCount = std::numeric_limits<std::size_t>::max();
constexpr double kHalfPi = std::numbers::pi / 2.0;
constexpr double kIntLimit = double(std::numeric_limits<int>::max());

enum class Kind : unsigned char { Any, Object, Array, String, Integer, Number, Boolean };

struct Schema;
class Checker;

/// An object's property: its key, its schema, whether it must be present.
struct Property {
    std::string_view key;
    const Schema* schema;
    bool required = false;
};

/// What a table cannot say (one property requiring another, and so on).
using Rule = void (*)(const json& object, const std::string& path, const Checker& checker);

struct Schema {
    Kind kind = Kind::Any;
    double min = -kInf, max = kInf;           ///< numbers and integers
    bool min_exclusive = false, max_exclusive = false;
    std::vector<json> one_of{};               ///< the allowed values (an enum), when not empty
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

class Checker {
public:
    explicit Checker(const std::string& name) : name_(name) {}

    [[noreturn]] void fail(const std::string& path, const std::string& what) const
    {
        throw SceneError(name_ + ": " + (path.empty() ? std::string("the glTF JSON") : path) + ": " + what);
    }

    void check(const json& v, const Schema& s, const std::string& path) const
    {
        if (!has_kind(v, s.kind)) fail(path, std::string("must be ") + kind_text(s.kind));
        if (!s.one_of.empty()) enumeration(v, s, path);
        if (s.kind == Kind::Integer || s.kind == Kind::Number) range(v.get<double>(), s, path);
        if (s.kind == Kind::Array) array(v, s, path);
        if (s.kind == Kind::Object) object(v, s, path);
        if (s.rule) s.rule(v, path, *this);
    }

private:
    static bool has_kind(const json& v, Kind k)
    {
        switch (k) {
            case Kind::Any: return true;
            case Kind::Object: return v.is_object();
            case Kind::Array: return v.is_array();
            case Kind::String: return v.is_string();
            case Kind::Boolean: return v.is_boolean();
            case Kind::Number: return v.is_number() && std::isfinite(v.get<double>());
            case Kind::Integer: return v.is_number_integer();  // as the validator, and tinygltf: 2.0 is not an integer
        }
        return false;
    }

    void enumeration(const json& v, const Schema& s, const std::string& path) const
    {
        for (const json& allowed : s.one_of)
            if (v == allowed) return;
        std::string list;
        for (const json& allowed : s.one_of) list += (list.empty() ? "" : ", ") + (allowed.is_string() ? allowed.get<std::string>() : allowed.dump());
        fail(path, "must be one of " + list + " (is " + v.dump() + ")");
    }

    void range(double x, const Schema& s, const std::string& path) const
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

    void array(const json& v, const Schema& s, const std::string& path) const
    {
        const std::size_t n = v.size();
        const auto items = [](std::size_t k) { return std::to_string(k) + (k == 1 ? " item" : " items"); };
        if (s.min_items == s.max_items && n != s.min_items) fail(path, "must have " + items(s.min_items) + " (has " + std::to_string(n) + ")");
        if (n < s.min_items) fail(path, "must have at least " + items(s.min_items) + " (has " + std::to_string(n) + ")");
        if (n > s.max_items) fail(path, "must have at most " + items(s.max_items) + " (has " + std::to_string(n) + ")");
        // Uniqueness by a hash of each item's JSON text: linear, as a
        // scene's node list can hold every one of 65,536 lights.
        std::unordered_map<std::string, std::size_t> seen;
        if (s.unique) seen.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
            if (s.items) check(v[i], *s.items, path + "[" + std::to_string(i) + "]");
            if (s.unique) {
                const auto [it, fresh] = seen.emplace(v[i].dump(), i);
                if (!fresh)
                    fail(path, "items must be unique (" + it->first + " is at [" + std::to_string(it->second) + "] and [" +
                                   std::to_string(i) + "])");
            }
        }
    }

    void object(const json& v, const Schema& s, const std::string& path) const
    {
        const std::string prefix = path.empty() ? "" : path + ".";
        for (const Property& p : s.properties) {
            const auto it = v.find(p.key);
            if (it == v.end()) {
                if (p.required) fail(prefix + std::string(p.key), "required but missing");
                continue;
            }
            check(*it, *p.schema, prefix + std::string(p.key));
        }
        if (s.values)
            for (const auto& [key, value] : v.items()) {
                bool listed = false;
                for (const Property& p : s.properties) listed = listed || p.key == key;
                if (!listed) check(value, *s.values, prefix + key);
            }
        if (const auto it = v.find("extensions"); it != v.end()) {
            // extension.schema.json: an object of objects, one per extension.
            const std::string where = prefix + "extensions";
            if (!it->is_object()) fail(where, "must be an object");
            for (const auto& [key, value] : it->items())
                if (!value.is_object()) fail(where + "." + key, "must be an object");
            for (const Property& p : s.extensions)
                if (const auto e = it->find(p.key); e != it->end()) check(*e, *p.schema, where + "." + std::string(p.key));
        }
    }

    const std::string& name_;
};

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

Schema integer_enum(std::vector<json> values) { return {.kind = Kind::Integer, .one_of = std::move(values)}; }
Schema string_enum(std::vector<json> values) { return {.kind = Kind::String, .one_of = std::move(values)}; }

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
                       .extensions = {{"KHR_materials_emissive_strength", &kEmissiveStrength},
                                      {"KHR_materials_specular", &kSpecular}}};

// --- texture, image, sampler ------------------------------------------------

/// EXT_texture_webp, KHR_texture_basisu, MSFT_texture_dds: the texture's other source.
const Schema kImageSource{.kind = Kind::Object, .properties = {{"source", &kId}}};
const Schema kTexture{.kind = Kind::Object,
                      .properties = {{"name", &kString}, {"sampler", &kId}, {"source", &kId}},
                      .extensions = {{"EXT_texture_webp", &kImageSource},
                                     {"KHR_texture_basisu", &kImageSource},
                                     {"MSFT_texture_dds", &kImageSource}}};

void image_rule(const json& o, const std::string& path, const Checker& c)
{
    const bool uri = o.contains("uri"), view = o.contains("bufferView");
    if (uri && view) c.fail(path, "has both uri and bufferView (one of them, not both)");
    if (!uri && !view) c.fail(path, "has neither uri nor bufferView (one of them is required)");
    if (view && !o.contains("mimeType")) c.fail(path + ".mimeType", "required with bufferView but missing");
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
const Schema kPrimitive{.kind = Kind::Object,
                        .properties = {{"attributes", &kAttributes, true},
                                       {"indices", &kId},
                                       {"material", &kId},
                                       {"mode", &kMode},
                                       {"targets", &kTargets}}};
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
const Schema kBufferView{.kind = Kind::Object,
                         .properties = {{"name", &kString},
                                        {"buffer", &kId, true},
                                        {"byteOffset", &kOffset},
                                        {"byteLength", &kCount, true},
                                        {"byteStride", &kStride},
                                        {"target", &kTarget}}};
const Schema kBuffer{.kind = Kind::Object, .properties = {{"name", &kString}, {"uri", &kString}, {"byteLength", &kCount, true}}};

// --- node, scene, camera, skin, animation -------------------------------------

const Schema kNodeLight{.kind = Kind::Object, .properties = {{"light", &kId, true}}};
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
                   .extensions = {{"KHR_lights_punctual", &kNodeLight}}};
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

void camera_rule(const json& o, const std::string& path, const Checker& c)
{
    const std::string type = o["type"].get<std::string>();
    const char* other = type == "perspective" ? "orthographic" : "perspective";
    if (!o.contains(type)) c.fail(path + "." + type, "required with type \"" + type + "\" but missing");
    if (o.contains(other)) c.fail(path + "." + other, "not allowed with type \"" + type + "\"");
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
const Schema kLight{.kind = Kind::Object,
                    .properties = {{"name", &kString},
                                   {"color", &kUnit3},
                                   {"intensity", &kNonNegative},
                                   {"type", &kLightType, true},
                                   {"range", &kPositive},
                                   {"spot", &kSpot}}};
const Schema kLights{.kind = Kind::Array, .items = &kLight, .min_items = 1};
const Schema kLightsPunctual{.kind = Kind::Object, .properties = {{"lights", &kLights, true}}};

// --- asset.schema.json, glTF.schema.json --------------------------------------

void asset_rule(const json& o, const std::string& path, const Checker& c)
{
    for (const char* key : {"version", "minVersion"}) {
        if (!o.contains(key)) continue;
        const std::string v = o[key].get<std::string>();
        const std::size_t dot = v.find('.');
        const auto digits = [](std::string_view s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string_view::npos; };
        if (dot == std::string::npos || !digits(std::string_view(v).substr(0, dot)) || !digits(std::string_view(v).substr(dot + 1)))
            c.fail(path + "." + key, "must be MAJOR.MINOR (is \"" + v + "\")");
    }
    const std::string v = o["version"].get<std::string>();
    if (v.substr(0, v.find('.')) != "2") c.fail(path + ".version", "glTF " + v + " is not glTF 2 (only 2.x is read)");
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

void check_gltf_schema(const nlohmann::json& doc, const std::string& name) { Checker(name).check(doc, kRoot, ""); }

}  // namespace hbig
