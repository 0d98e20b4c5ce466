#include "scene/gltf_material_json.h"

#include "scene/scene.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace hbig {
namespace {

void texture_info(const nlohmann::json& parent, const char* key, const std::string& where)
{
    if (!parent.is_object() || !parent.contains(key)) return;
    const nlohmann::json& info = parent[key];
    const std::string path = where + "." + key;
    if (!info.is_object()) throw SceneError(path + ": must be an object");
    if (info.contains("texCoord") && !info["texCoord"].is_number_unsigned())
        throw SceneError(path + ".texCoord: must be a non-negative integer");
    // tinygltf drops an extension that is not an object without a word.
    if (info.contains("extensions") && info["extensions"].is_object() && info["extensions"].contains("KHR_texture_transform") &&
        !info["extensions"]["KHR_texture_transform"].is_object())
        throw SceneError(path + ".extensions.KHR_texture_transform: must be an object");
}

}  // namespace

void check_material_json(const nlohmann::json& gltf, const std::string& name)
{
    if (!gltf.contains("materials") || !gltf["materials"].is_array()) return;
    const nlohmann::json& materials = gltf["materials"];
    for (std::size_t i = 0; i < materials.size(); ++i) {
        const nlohmann::json& m = materials[i];
        if (!m.is_object()) continue;
        const std::string where = name + ": materials[" + std::to_string(i) + "]";
        if (m.contains("alphaMode")) {
            const nlohmann::json& v = m["alphaMode"];
            if (!v.is_string() || (v != "OPAQUE" && v != "MASK" && v != "BLEND"))
                throw SceneError(where + ".alphaMode: must be \"OPAQUE\", \"MASK\" or \"BLEND\" (is " + v.dump() + ")");
        }
        if (m.contains("alphaCutoff")) {
            const nlohmann::json& v = m["alphaCutoff"];
            if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0)
                throw SceneError(where + ".alphaCutoff: must be a finite number >= 0 (is " + v.dump() + ")");
        }
        if (m.contains("doubleSided") && !m["doubleSided"].is_boolean())
            throw SceneError(where + ".doubleSided: must be a boolean (is " + m["doubleSided"].dump() + ")");
        texture_info(m, "emissiveTexture", where);
        texture_info(m, "normalTexture", where);
        texture_info(m, "occlusionTexture", where);
        if (m.contains("pbrMetallicRoughness")) {
            texture_info(m["pbrMetallicRoughness"], "baseColorTexture", where + ".pbrMetallicRoughness");
            texture_info(m["pbrMetallicRoughness"], "metallicRoughnessTexture", where + ".pbrMetallicRoughness");
        }
    }
}

}  // namespace hbig
