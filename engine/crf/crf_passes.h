#pragma once
// The CRF's compute passes (shaders/crf), each declared once
// (engine/vk/pass.h), with the host mirrors of their push constants.
// Binding names are the shaders' block and texel-buffer names; a channel
// group array of crf/groups.glsl (DECLARE_GROUPS) is six bindings, Name0 ..
// Name5 (set_channel_groups fills them).

#include <cstdint>
#include <span>
#include <string_view>

#include "engine/vk/pass.h"

namespace semfuse::engine::crf_passes {

using vk::storage;
using vk::texels;
using vk::uniform;

struct PointsPush {
  uint32_t points;
};
struct GainPush {
  float gain;
};
struct FillPush {
  uint32_t first_lattice_point, end_lattice_point, first_entry;
};
struct NeighborPush {
  uint32_t lattice_points, direction;
};
struct TargetPush {
  uint32_t target;
};
struct WindowPush {
  uint32_t end, first;  // lattice points [first, end)
};
struct SlicePush {
  uint32_t points;
  float kernel_weight, gain;
};

// Binds `ranges` (six: kGroupsPerPass of engine/crf/gpu_lattice.h) as the
// channel groups `name`0 .. `name`5 of crf/groups.glsl.
void set_channel_groups(vk::PassResources& resources, std::string_view name, std::span<const vk::BufferRange> ranges);

#define SEMFUSE_CRF_GROUPS(bind, Name) \
  bind(#Name "0"), bind(#Name "1"), bind(#Name "2"), bind(#Name "3"), bind(#Name "4"), bind(#Name "5")

inline constexpr vk::PassBinding kPackPairsBindings[] = {SEMFUSE_CRF_GROUPS(storage, Values), storage("Pairs")};
inline constexpr vk::PassDeclaration kPackPairs{"crf/pack_pairs", kPackPairsBindings, sizeof(PointsPush)};

inline constexpr vk::PassBinding kEmbedBindings[] = {
    uniform("LatticeParams"), storage("LatticeHashKeys"), storage("LatticeHashValues"), texels("features"),
    storage("Groups"),        storage("SliceIndex0"),     storage("SliceIndex1"),       storage("SliceWeight0"),
    storage("SliceWeight1"),  storage("SelfWeight"),      storage("LatticeKeys"),       storage("Counters")};
inline constexpr vk::PassDeclaration kLatticeEmbed{"crf/lattice_embed", kEmbedBindings, sizeof(GainPush)};

inline constexpr vk::PassBinding kResolveBindings[] = {uniform("LatticeParams"), storage("LatticeHashKeys"),
                                                       storage("LatticeHashValues"), storage("SliceIndex0"),
                                                       storage("SliceIndex1"), storage("Counts")};
inline constexpr vk::PassDeclaration kLatticeResolve{"crf/lattice_resolve", kResolveBindings, 0};

inline constexpr vk::PassBinding kFillBindings[] = {uniform("LatticeParams"), storage("SliceIndex0"),
                                                    storage("SliceIndex1"),   storage("SliceWeight0"),
                                                    storage("SliceWeight1"),  storage("Offsets"),
                                                    storage("Cursors"),       storage("SplatList")};
inline constexpr vk::PassDeclaration kLatticeFill{"crf/lattice_fill", kFillBindings, sizeof(FillPush)};

inline constexpr vk::PassBinding kNeighborBindings[] = {uniform("LatticeParams"), texels("hash_key_texels"),
                                                        texels("hash_value_texels"), texels("lattice_keys"),
                                                        storage("Neighbors")};
inline constexpr vk::PassDeclaration kLatticeNeighbors{"crf/lattice_neighbors", kNeighborBindings,
                                                       sizeof(NeighborPush)};

inline constexpr vk::PassBinding kTargetBindings[] = {uniform("LatticeParams"), storage("LatticeHashKeys"),
                                                      storage("LatticeHashValues"), storage("LatticeKeys"),
                                                      storage("Groups"),        storage("Targets"),
                                                      storage("SliceIndex0"),   storage("TargetIndex")};
inline constexpr vk::PassDeclaration kLatticeTargets{"crf/lattice_targets", kTargetBindings, sizeof(TargetPush)};

inline constexpr vk::PassBinding kSplatBindings[] = {texels("offsets"), texels("splat_list"), texels("q"),
                                                     storage("Lattice"), texels("order")};
inline constexpr vk::PassDeclaration kLatticeSplat{"crf/lattice_splat", kSplatBindings, sizeof(WindowPush)};

inline constexpr vk::PassBinding kBlurBindings[] = {texels("neighbors"), texels("a"), storage("Output")};
inline constexpr vk::PassDeclaration kLatticeBlur{"crf/lattice_blur", kBlurBindings, sizeof(WindowPush)};

inline constexpr vk::PassBinding kSliceBindings[] = {
    texels("slice_index0"),  texels("slice_index1"),  texels("slice_weight0"), texels("slice_weight1"),
    texels("target_index1"), texels("target_index2"), texels("target_index3"), texels("target_weight"),
    texels("self_weight"),   texels("v"),             texels("q"),             SEMFUSE_CRF_GROUPS(storage, Messages),
    SEMFUSE_CRF_GROUPS(storage, Unary),               storage("Softmax")};
inline constexpr vk::PassDeclaration kLatticeSlice{"crf/lattice_slice", kSliceBindings, sizeof(SlicePush)};

inline constexpr vk::PassBinding kLogitsBindings[] = {SEMFUSE_CRF_GROUPS(storage, Unary),
                                                      SEMFUSE_CRF_GROUPS(storage, Logits), storage("Softmax")};
inline constexpr vk::PassDeclaration kMeanFieldLogits{"crf/mean_field_logits", kLogitsBindings, sizeof(PointsPush)};

inline constexpr vk::PassBinding kNormalizeBindings[] = {
    texels("m0"), texels("m1"), texels("m2"), texels("m3"), texels("m4"), texels("m5"),
    SEMFUSE_CRF_GROUPS(storage, Marginals), texels("state"), storage("Pairs")};
inline constexpr vk::PassDeclaration kMeanFieldNormalize{"crf/mean_field_normalize", kNormalizeBindings,
                                                         sizeof(PointsPush)};

#undef SEMFUSE_CRF_GROUPS

inline constexpr const vk::PassDeclaration* kAll[] = {
    &kPackPairs,    &kLatticeEmbed, &kLatticeResolve, &kLatticeFill,     &kLatticeNeighbors,  &kLatticeTargets,
    &kLatticeSplat, &kLatticeBlur,  &kLatticeSlice,   &kMeanFieldLogits, &kMeanFieldNormalize};

}  // namespace semfuse::engine::crf_passes
