// Path guiding: where light comes from, learned during the training passes, so that scattering can
// send rays towards it (docs/DESIGN.md, "Path guiding").
//
// Spatial part: a binary tree over the scene bounds whose leaves split at the midpoint of their longest
// side once enough records landed in them since their last rebuild, as often as halving brings the
// records per leaf under the threshold (which grows with the square root of the records an iteration
// learns from, as those double; Mueller et al. 2017's rule, in our own form).
// Directional part, per leaf: a quadtree over the unit square that the sphere of directions maps to with
// an equal-area cylindrical map (u = (cos theta + 1) / 2, v = phi / 2 pi), so a square region's share of
// the sphere is its area. Each node holds the energy recorded in its four quadrants; sampling warps a
// point of the square down by energy (GuideDistribution::sample), so pdf(direction) = (leaf energy / total energy) /
// (leaf area * 4 pi).
//
// Each leaf keeps, per side a surface faces (guiding_side), two quadtrees: `sampling` (frozen during a pass: what the
// tracer draws from) and `collecting` (what this pass's records go to). After every training pass the collected tree
// becomes the sampling one and a new collecting tree is refined from it (quadrants holding more than a share of the
// energy are subdivided, down to a maximum depth), so the structure follows the light. A sampling tree with no energy
// is not used: the tracer then samples the BSDF alone.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "math.h"
#include "radiance_cache.h"  // Bounds

namespace adrrs {

// What one scattering taught, in the form the field adds it (GuidingField::add, serial: what the tracer
// can work out on its own thread it does there): radiance arrived at a point of spatial leaf `leaf`
// (GuidingField::leaf_of, unchanged until end_pass) from the direction whose square coordinates
// (direction_to_square) are (u, v), and splats `energy` there: its |radiance| x side_cosine over the
// solid-angle density it was drawn with, an estimate of that integral.
struct GuidingRecord {
    uint32_t leaf = 0;
    float u = 0.f, v = 0.f;
    float energy = 0.f;
    uint8_t side = 0;  // guiding_side() of the surface there
    // Where the direction was drawn from a guide mixture: the sample's squared contribution
    // (f cos x radiance, mean RGB) over pdf, and the guide's and the BSDF's own densities there - what
    // estimates, for any mixing fraction, the second moment it would have given (GuidingField's
    // MixMoments). Both densities 0: not drawn from a guide mixture.
    float moment = 0.f;
    float guide_pdf = 0.f;
    float bsdf_pdf = 0.f;
};

// The mixing fractions a region chooses from (share of directions drawn from the guide): 0 (the BSDF
// alone: where the guide does not help, it then costs no lookups once learning ends) to 0.9 (never 1:
// the guide may miss directions the BSDF reaches).
inline constexpr int kMixChoices = 10;
inline constexpr float mix_choice(int k) { return 0.1f * float(k); }

// Which of the six axis-aligned sides a surface faces (the dominant axis of its normal, oriented towards
// where the ray came from, and its sign). Each spatial leaf learns one distribution per side, so the two
// faces of a thin wall - lit from one room, dark from the other - do not share one.
inline uint8_t guiding_side(Vec3 n) {
    const float ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
    const int axis = ax >= ay && ax >= az ? 0 : ay >= az ? 1 : 2;
    return uint8_t(axis * 2 + (n[axis] < 0.f ? 1 : 0));
}

// The cosine a side's distributions are learned with: |cos| between a direction and the side's axis.
// Each record's splat is weighted by it, so the guide draws in proportion to incident radiance times
// the cosine (the product a diffuse surface needs; exact for surfaces facing the axis, and on both
// hemispheres, as transmission needs the lower one).
inline float side_cosine(Vec3 dir, uint8_t side) { return std::fabs(dir[(side >> 1) % 3]); }

// Equal-area map between unit directions and [0, 1)^2.
Vec3 square_to_direction(float u, float v);
void direction_to_square(Vec3 d, float& u, float& v);

// A node of a directional quadtree: its four quadrants' energies (or, once frozen, their probabilities)
// and their children.
struct DirectionalNode {
    float energy[4] = {0.f, 0.f, 0.f, 0.f};  // quadrants: 0 = (low u, low v), 1 = (high u, low v), 2, 3
    uint32_t child[4] = {0, 0, 0, 0};  // 0: the quadrant is a leaf (node 0 is the root, never a child)
};

// A frozen directional distribution as the tracer reads it: a view of nodes stored elsewhere (in the
// field's packed array, where a leaf's six sides lie together: a lookup then reaches its distribution
// through one index instead of a chain of pointers). Empty where nothing usable was learned.
class GuideDistribution {
public:
    GuideDistribution() = default;
    GuideDistribution(const DirectionalNode* nodes, float fraction, float mean_energy)
        : nodes_(nodes), fraction_(fraction), mean_energy_(mean_energy) {}
    explicit operator bool() const { return nodes_ != nullptr; }
    // The direction with density pdf() (solid angle) that the point (u, v) of the unit square warps to,
    // and its pdf (found on the way down, without mapping the direction back). Each level splits the
    // point's cell between its quadrants in proportion to their probabilities and rescales the point
    // into the one it lands in, so well-spread points (a Sobol pair) stay spread over the quadrants.
    Vec3 sample(float u, float v, float& pdf) const;
    float pdf(Vec3 dir) const;
    // pdf() of the direction with square coordinates (u, v) (direction_to_square).
    float pdf_at_square(float u, float v) const;
    // DirectionalTree::fraction() and mean_energy() of the tree this views.
    float fraction() const { return fraction_; }
    float mean_energy() const { return mean_energy_; }

private:
    const DirectionalNode* nodes_ = nullptr;
    float fraction_ = -1.f;
    float mean_energy_ = 0.f;
};

class DirectionalTree {
public:
    DirectionalTree();  // one node: the four quadrants of the square, no energy

    void record(Vec3 dir, float energy);  // not after freeze()
    void record_at_square(float u, float v, float energy);  // record() of the direction at (u, v)
    // Turns each node's energies into its quadrants' probabilities (what sampling and pdf() then read
    // without a sum and a division per level); total() keeps the energy.
    void freeze();
    // What sampling reads: a view of this tree's nodes, empty unless frozen and usable().
    GuideDistribution distribution() const {
        return frozen_ && usable() ? GuideDistribution(nodes_.data(), fraction_, mean_energy()) : GuideDistribution();
    }
    const std::vector<DirectionalNode>& frozen_nodes() const { return nodes_; }
    bool usable() const { return total() > 0.f; }
    float total() const { return frozen_ ? total_ : node_sum(nodes_[0]); }
    uint64_t records() const { return records_; }
    // The share of directions to draw from this tree at its region, learned with it (< 0: not learned,
    // the settings' guiding_fraction applies; 0: BSDF sampling alone does best here).
    float fraction() const { return fraction_; }
    void set_fraction(float f) { fraction_ = f; }
    // The mean splat over the records learned, zeros included: an estimate of what the tree learned
    // (|radiance| x side_cosine / pdf) integrated over the sphere, so pdf(w) x it estimates that at w.
    float mean_energy() const { return records_ ? total() / float(records_) : 0.f; }
    // A tree with this one's energy distribution as its structure: quadrants holding more than
    // `threshold` of the total energy are subdivided (to max_depth levels), the rest are leaves; no energy.
    DirectionalTree refined(float threshold, uint32_t max_depth) const;
    size_t nodes() const { return nodes_.size(); }
    size_t bytes() const { return nodes_.size() * sizeof(Node); }
    uint32_t depth() const;

private:
    using Node = DirectionalNode;
    void refine_into(DirectionalTree& out, uint32_t out_node, uint32_t node, float share, float total, float threshold,
                     uint32_t depth, uint32_t max_depth) const;
    static float node_sum(const Node& n) { return n.energy[0] + n.energy[1] + n.energy[2] + n.energy[3]; }
    std::vector<Node> nodes_;
    uint64_t records_ = 0;
    bool frozen_ = false;
    float total_ = 0.f;
    float fraction_ = -1.f;
};

struct GuidingSettings {
    uint32_t split_records = 4000;  // a leaf with more records than this x sqrt(2^generation) splits
    uint32_t min_records = 256;  // records before a leaf's first rebuild
    uint32_t max_spatial_depth = 24;
    float refine_threshold = 0.01f;  // directional quadrants above this share of the energy are subdivided
    uint32_t max_directional_depth = 12;
    uint32_t min_mix_records = 64;  // guided records a side needs before it picks its own mixing fraction
    size_t max_bytes = size_t(64) << 20;  // beyond it leaves stop splitting
};

class GuidingField {
public:
    GuidingField(const Bounds& scene_bounds, const GuidingSettings& settings);

    // The sampling distribution at p for a surface facing `side` (guiding_side), empty where nothing
    // usable has been learned.
    GuideDistribution sampling_at(Vec3 p, uint8_t side) const { return sampling_in(leaf_of(p), side); }
    // The spatial leaf holding p (what records name), and the sampling distribution of one of its sides.
    uint32_t leaf_of(Vec3 p) const;
    GuideDistribution sampling_in(uint32_t leaf, uint8_t side) const;
    // Adds records to the collecting trees (single-threaded; the session merges per-tile buffers in tile
    // order, so the result does not depend on the thread count).
    void add(const std::vector<GuidingRecord>& records);
    // After a pass: a leaf whose records since its last rebuild are at least twice those its sampling
    // trees were built from (or min_records the first time) rebuilds: the collected trees become the
    // sampling trees, the leaf splits if it holds many records, and new collecting trees are refined
    // from the sampling ones. So each leaf's iterations double in records, whatever the pass sizes.
    void end_pass();

    size_t leaves() const;
    size_t bytes() const;
    uint64_t records() const { return records_; }
    // The mean mixing fraction over the sampling trees that learned one, and (in `sides`) how many did.
    double mean_fraction(size_t& sides) const;

private:
    // The spatial tree: what a lookup walks, 16 bytes a node, children adjacent (a walk over nodes
    // that also held their boxes was 12% of a guided render in perf).
    struct Cut {
        float split = 0.f;
        uint32_t first_child = 0;  // 0: a leaf
        uint32_t leaf = 0;  // index into leaves_ when a leaf
        uint32_t axis = 0;
    };
    // Beside each cut, what only splitting needs.
    struct Region {
        Bounds box;
        uint32_t depth = 0;
    };
    static constexpr int kSides = 6;
    // Per side, the second moment a guided continuation would have had with each mix_choice(), summed
    // over this iteration's records (estimated from samples of the sampling tree's mixture: a record
    // drawn with density p_s contributes moment / (a p_guide + (1 - a) p_bsdf)).
    struct MixMoments {
        double sum[kMixChoices] = {};
        uint64_t records = 0;
    };
    struct Leaf {
        DirectionalTree sampling[kSides], collecting[kSides];
        MixMoments mix[kSides];
        uint64_t pass_records = 0;  // since the last rebuild
        uint64_t built_from = 0;  // records the sampling trees were learned from
        uint32_t generation = 0;  // rebuilds so far
        size_t bytes() const;
    };
    void split(uint32_t node, uint32_t levels, size_t& used);
    void build_shortcut();
    void pack();

    // The sampling trees as lookups read them, rebuilt whenever they change (pack()): per leaf and side
    // (leaf * kSides + side) where its nodes start in packed_nodes_ (kUnusable: nothing learned) and
    // what GuideDistribution carries. A lookup through the leaves' own trees went from the Leaf to the
    // tree object to its node vector: 5-9% of a guided render at equal samples (two rooms, 2 threads).
    static constexpr uint32_t kUnusable = ~0u;
    struct PackedSide {
        uint32_t first_node = kUnusable;
        float fraction = -1.f;
        float mean_energy = 0.f;
    };
    std::vector<PackedSide> packed_sides_;
    std::vector<DirectionalNode> packed_nodes_;

    GuidingSettings settings_;
    std::vector<Cut> cuts_;
    std::vector<Region> regions_;  // one per cut
    std::vector<Leaf> leaves_;
    uint64_t records_ = 0;
    // A uniform grid over the root box holding, per cell, the deepest cut whose region contains the
    // whole cell: a lookup starts its walk there (the walk from the root, a chain of dependent loads,
    // was 8% of a guided render). Rebuilt whenever leaves split.
    static constexpr float kShortcutCells = 32.f;  // along the root box's longest side
    std::vector<uint32_t> shortcut_;
    uint32_t shortcut_dims_[3] = {1, 1, 1};
    Vec3 shortcut_scale_;  // cells per unit length, per axis
};

}  // namespace adrrs
