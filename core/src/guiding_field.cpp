#include "guiding_field.h"

#include <algorithm>
#include <cmath>

namespace adrrs {

Vec3 square_to_direction(float u, float v) {
    const float z = 2.f * u - 1.f;
    const float r = std::sqrt(std::max(0.f, 1.f - z * z));
    const float phi = 2.f * kPi * v;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

namespace {
// atan2 to within 1.2e-7 rad (float rounding is 6e-8 at 1): an odd polynomial for atan on [0, 1]
// (weighted least-squares fit to atan(t)/t in t^2, our own), then the octant. glibc's atan2f was 5% of
// a guided render; sampling and pdf() still agree on every quadrant but a band of that width at its
// edges, as they do with any float atan2.
float atan2_accurate(float y, float x) {
    const float ax = std::fabs(x), ay = std::fabs(y);
    const float hi = std::max(ax, ay);
    if (!(hi > 0.f)) return 0.f;
    const float t = std::min(ax, ay) / hi;
    const float t2 = t * t;
    float a = -0.004053288f;
    a = a * t2 + 0.021857386f;
    a = a * t2 - 0.055902503f;
    a = a * t2 + 0.096413016f;
    a = a * t2 - 0.139081821f;
    a = a * t2 + 0.199464470f;
    a = a * t2 - 0.333298475f;
    a = a * t2 + 0.999999344f;
    a *= t;
    if (ay > ax) a = 0.5f * kPi - a;
    if (x < 0.f) a = kPi - a;
    return y < 0.f ? -a : a;
}
}  // namespace

void direction_to_square(Vec3 d, float& u, float& v) {
    u = std::clamp(0.5f * (d.z + 1.f), 0.f, 0.99999994f);
    float phi = atan2_accurate(d.y, d.x);
    if (phi < 0.f) phi += 2.f * kPi;
    v = std::clamp(phi * (0.5f / kPi), 0.f, 0.99999994f);
}

namespace {
// A point of the square as the quadrants a walk down the quadtree takes: bit 23 - k of each coordinate
// is the quadrant's side at level k. What halving and rescaling (u, v) at every level gives, exactly (a
// float u in [0, 1) times 2^24 is exact, and so is its integer part), but without the chain of float
// operations from one level to the next that a walk used to wait on.
struct SquarePath {
    uint32_t u, v;
    SquarePath(float fu, float fv) : u(fixed(fu)), v(fixed(fv)) {}
    // The quadrant at `level` (0: the root's): 0 = (low u, low v), 1 = (high u, low v), 2, 3. Past 24
    // levels the point is at its cell's low corner, as rescaling floats would leave it.
    int quadrant(uint32_t level) const {
        if (level > 23) return 0;
        const uint32_t shift = 23 - level;
        return int((u >> shift) & 1u) + 2 * int((v >> shift) & 1u);
    }
    // Below 0 or NaN: 0; from 1 up: just under 1 (the walk clamped its coordinates the same way).
    static uint32_t fixed(float f) { return f > 0.f ? uint32_t(std::min(f, 0.99999994f) * 16777216.f) : 0u; }
};
}  // namespace

DirectionalTree::DirectionalTree() : nodes_(1) {}

void DirectionalTree::freeze() {
    if (frozen_) return;
    total_ = node_sum(nodes_[0]);
    for (Node& n : nodes_) {
        const float sum = node_sum(n);
        for (float& e : n.energy) e = sum > 0.f ? e / sum : 0.f;
    }
    frozen_ = true;
}

void DirectionalTree::record(Vec3 dir, float energy) {
    float u = 0.f, v = 0.f;
    if (energy > 0.f) direction_to_square(dir, u, v);  // zeros only count
    record_at_square(u, v, energy);
}

void DirectionalTree::record_at_square(float u, float v, float energy) {
    ++records_;
    if (frozen_ || !(energy > 0.f) || !std::isfinite(energy)) return;
    const SquarePath path(u, v);
    uint32_t node = 0;
    for (uint32_t level = 0;; ++level) {
        const int q = path.quadrant(level);
        nodes_[node].energy[q] += energy;
        const uint32_t c = nodes_[node].child[q];
        if (c == 0) return;
        node = c;
    }
}

namespace {
// Where x in [0, 1) lands when [0, 1) is cut in proportion into a low part of probability `low` and a
// high part of `high`: which part (a part without probability is never taken, whatever rounding does),
// and x rescaled to [0, 1) within it. Rescaling stretches x's rounding by the inverse of the part's
// share, so a point keeps about 24 + log2(P) bits within a leaf quadrant of probability P: only the
// rarely drawn quadrants are placed coarsely.
bool take_high(float& x, float low, float high) {
    const float total = low + high;
    const bool high_side = !(low > 0.f) || (high > 0.f && x * total >= low);
    x = high_side ? (x * total - low) / high : x * total / low;
    x = std::clamp(x, 0.f, 0.99999994f);
    return high_side;
}
}  // namespace

Vec3 GuideDistribution::sample(float u, float v, float& pdf) const {
    u = std::clamp(u, 0.f, 0.99999994f);
    v = std::clamp(v, 0.f, 0.99999994f);
    float u0 = 0.f, v0 = 0.f, size = 1.f;
    float density = 1.f;  // over the unit square, as pdf() multiplies it up
    uint32_t node = 0;
    for (;;) {
        const DirectionalNode& n = nodes_[node];
        // A usable tree has probability at the root, and a child's quadrants hold what its parent quadrant
        // holds, so the half and then the quadrant taken have probability (quadrants: 0 = (low u, low v),
        // 1 = (high u, low v), 2, 3). v picks the half, u the quadrant within it.
        const float* p = n.energy;  // frozen: the quadrants' probabilities
        const int high_v = take_high(v, p[0] + p[1], p[2] + p[3]) ? 2 : 0;
        const int q = high_v + (take_high(u, p[high_v], p[high_v + 1]) ? 1 : 0);
        density *= 4.f * p[q];
        size *= 0.5f;
        u0 += size * float(q & 1);
        v0 += size * float(q >> 1);
        if (n.child[q] == 0) break;
        node = n.child[q];
    }
    pdf = density * (1.f / (4.f * kPi));
    return square_to_direction(u0 + size * u, v0 + size * v);
}

float GuideDistribution::pdf(Vec3 dir) const {
    if (!nodes_) return 0.f;
    float u, v;
    direction_to_square(dir, u, v);
    return pdf_at_square(u, v);
}

float GuideDistribution::pdf_at_square(float u, float v) const {
    if (!nodes_) return 0.f;
    float density = 1.f;  // over the unit square
    const SquarePath path(u, v);
    uint32_t node = 0;
    for (uint32_t level = 0;; ++level) {
        const DirectionalNode& n = nodes_[node];
        const int q = path.quadrant(level);
        const float p = n.energy[q];
        if (!(p > 0.f)) return 0.f;
        density *= 4.f * p;
        if (n.child[q] == 0) break;
        node = n.child[q];
    }
    return density * (1.f / (4.f * kPi));
}

uint32_t DirectionalTree::depth() const {
    std::vector<std::pair<uint32_t, uint32_t>> stack{{0u, 1u}};
    uint32_t deepest = 0;
    while (!stack.empty()) {
        const auto [node, d] = stack.back();
        stack.pop_back();
        deepest = std::max(deepest, d);
        for (uint32_t c : nodes_[node].child)
            if (c) stack.push_back({c, d + 1});
    }
    return deepest;
}

DirectionalTree DirectionalTree::refined(float threshold, uint32_t max_depth) const {
    DirectionalTree out;
    const float t = total();
    if (t > 0.f) refine_into(out, 0, 0, 1.f, t, threshold, 1, max_depth);
    return out;
}

// Quadrants with more than `threshold` of the energy get a child node; where this tree already has one,
// its finer distribution decides further down, else the new child is one level of uniform quadrants.
void DirectionalTree::refine_into(DirectionalTree& out, uint32_t out_node, uint32_t node, float parent_share,
                                  float total, float threshold, uint32_t depth, uint32_t max_depth) const {
    for (int q = 0; q < 4; ++q) {
        // The quadrant's share of all the energy: its energy over the total, or (frozen) the product of
        // the probabilities down to it.
        const float share = frozen_ ? parent_share * nodes_[node].energy[q] : nodes_[node].energy[q] / total;
        if (!(share > threshold) || depth >= max_depth) continue;
        const uint32_t c = uint32_t(out.nodes_.size());
        out.nodes_.emplace_back();
        out.nodes_[out_node].child[q] = c;
        const uint32_t old_child = nodes_[node].child[q];
        if (old_child) refine_into(out, c, old_child, share, total, threshold, depth + 1, max_depth);
    }
}

// ---- The spatial tree ----------------------------------------------------------------------------------

GuidingField::GuidingField(const Bounds& scene_bounds, const GuidingSettings& settings) : settings_(settings) {
    Region root;
    root.box = scene_bounds;
    if (root.box.empty()) root.box = Bounds{{-1.f, -1.f, -1.f}, {1.f, 1.f, 1.f}};
    // A little margin, so points on the bounds' faces fall inside.
    const Vec3 pad = (root.box.hi - root.box.lo) * 1e-3f + Vec3(1e-4f, 1e-4f, 1e-4f);
    root.box.lo = root.box.lo - pad;
    root.box.hi = root.box.hi + pad;
    regions_.push_back(root);
    cuts_.emplace_back();
    leaves_.emplace_back();
    const Vec3 extent = root.box.hi - root.box.lo;
    const float longest = std::max(extent.x, std::max(extent.y, extent.z));
    for (int a = 0; a < 3; ++a) {
        shortcut_dims_[a] = std::max(1u, uint32_t(std::ceil(kShortcutCells * extent[a] / longest)));
        shortcut_scale_[a] = float(shortcut_dims_[a]) / extent[a];
    }
    build_shortcut();
    pack();
}

void GuidingField::build_shortcut() {
    const Bounds& root = regions_[0].box;
    const uint32_t nx = shortcut_dims_[0], ny = shortcut_dims_[1], nz = shortcut_dims_[2];
    shortcut_.assign(size_t(nx) * ny * nz, 0u);
    for (uint32_t z = 0; z < nz; ++z)
        for (uint32_t y = 0; y < ny; ++y)
            for (uint32_t x = 0; x < nx; ++x) {
                const uint32_t cell[3] = {x, y, z};
                float lo[3], hi[3];
                for (int a = 0; a < 3; ++a) {
                    lo[a] = root.lo[a] + float(cell[a]) / shortcut_scale_[a];
                    hi[a] = root.lo[a] + float(cell[a] + 1) / shortcut_scale_[a];
                }
                // Descend while the cell lies wholly on one side of the cut. A point that rounding puts
                // in the cell beside its own may end in that cell's leaf: harmless, the guide is only a
                // density chosen per point, and every lookup of the same point agrees.
                uint32_t node = 0;
                while (cuts_[node].first_child) {
                    const Cut& c = cuts_[node];
                    if (hi[c.axis] <= c.split)
                        node = c.first_child;
                    else if (lo[c.axis] >= c.split)
                        node = c.first_child + 1;
                    else
                        break;
                }
                shortcut_[(size_t(z) * ny + y) * nx + x] = node;
            }
}

uint32_t GuidingField::leaf_of(Vec3 p) const {
    const float coords[3] = {p.x, p.y, p.z};
    const Bounds& root = regions_[0].box;
    uint32_t cell[3];
    for (int a = 0; a < 3; ++a) {
        const float f = (coords[a] - root.lo[a]) * shortcut_scale_[a];
        // Outside the box (or NaN): the nearest cell.
        cell[a] = f > 0.f ? std::min(uint32_t(f), shortcut_dims_[a] - 1) : 0u;
    }
    uint32_t node = shortcut_[(size_t(cell[2]) * shortcut_dims_[1] + cell[1]) * shortcut_dims_[0] + cell[0]];
    for (;;) {
        const Cut& c = cuts_[node];
        if (!c.first_child) return c.leaf;
        node = c.first_child + (coords[c.axis] < c.split ? 0u : 1u);
    }
}

GuideDistribution GuidingField::sampling_in(uint32_t leaf, uint8_t side) const {
    const PackedSide& s = packed_sides_[size_t(leaf) * kSides + side % kSides];
    return s.first_node == kUnusable ? GuideDistribution()
                                     : GuideDistribution(&packed_nodes_[s.first_node], s.fraction, s.mean_energy);
}

void GuidingField::pack() {
    packed_sides_.assign(leaves_.size() * kSides, PackedSide{});
    packed_nodes_.clear();
    for (size_t l = 0; l < leaves_.size(); ++l)
        for (int s = 0; s < kSides; ++s) {
            const GuideDistribution d = leaves_[l].sampling[s].distribution();
            if (!d) continue;
            const std::vector<DirectionalNode>& nodes = leaves_[l].sampling[s].frozen_nodes();
            PackedSide& out = packed_sides_[l * kSides + s];
            out.first_node = uint32_t(packed_nodes_.size());
            out.fraction = d.fraction();
            out.mean_energy = d.mean_energy();
            packed_nodes_.insert(packed_nodes_.end(), nodes.begin(), nodes.end());
        }
}

size_t GuidingField::Leaf::bytes() const {
    size_t n = sizeof(Leaf);
    for (int s = 0; s < kSides; ++s) n += sampling[s].bytes() + collecting[s].bytes();
    return n;
}

void GuidingField::add(const std::vector<GuidingRecord>& records) {
    for (const GuidingRecord& r : records) {
        Leaf& leaf = leaves_.at(r.leaf);
        ++leaf.pass_records;
        ++records_;
        leaf.collecting[r.side % kSides].record_at_square(r.u, r.v, r.energy);
        if (r.guide_pdf > 0.f || r.bsdf_pdf > 0.f) {
            MixMoments& m = leaf.mix[r.side % kSides];
            ++m.records;
            if (!(r.moment > 0.f) || !std::isfinite(r.moment)) continue;
            for (int k = 0; k < kMixChoices; ++k) {
                const float a = mix_choice(k);
                const float p = a * r.guide_pdf + (1.f - a) * r.bsdf_pdf;
                if (p > 0.f) m.sum[k] += double(r.moment) / double(p);
            }
        }
    }
}

void GuidingField::end_pass() {
    const size_t count = cuts_.size();
    size_t used = bytes();
    bool rebuilt = false;  // sampling trees (and leaves) change only when a leaf rebuilds
    for (size_t i = 0; i < count; ++i) {
        if (cuts_[i].first_child) continue;
        Leaf& leaf = leaves_[cuts_[i].leaf];
        if (leaf.pass_records < std::max<uint64_t>(settings_.min_records, 2 * leaf.built_from)) continue;
        rebuilt = true;
        for (int s = 0; s < kSides; ++s) {
            // The fraction with the least estimated second moment, once enough guided records say so
            // (else the one learned before, if any, stays).
            float fraction = leaf.sampling[s].fraction();
            const MixMoments& m = leaf.mix[s];
            if (m.records >= settings_.min_mix_records) {
                int best = 0;
                for (int k = 1; k < kMixChoices; ++k)
                    if (m.sum[k] < m.sum[best]) best = k;
                if (m.sum[best] > 0.0) fraction = mix_choice(best);
            }
            leaf.mix[s] = MixMoments();
            if (leaf.collecting[s].usable()) {
                leaf.sampling[s] = std::move(leaf.collecting[s]);
                leaf.sampling[s].freeze();
            }
            leaf.sampling[s].set_fraction(fraction);
            leaf.collecting[s] = leaf.sampling[s].refined(settings_.refine_threshold, settings_.max_directional_depth);
        }
        const double split_at = double(settings_.split_records) * std::pow(2.0, 0.5 * leaf.generation);
        // As many halvings as bring the records per leaf under the threshold (assuming they halve too).
        uint32_t levels = 0;
        for (double n = double(leaf.pass_records); n > split_at && levels < 8; n *= 0.5) ++levels;
        // Each half learned about half of them: that is what its next rebuild doubles.
        leaf.built_from = leaf.pass_records >> levels;
        leaf.pass_records = 0;
        ++leaf.generation;
        const uint32_t depth = regions_[i].depth;
        levels = std::min(levels, settings_.max_spatial_depth > depth ? settings_.max_spatial_depth - depth : 0u);
        split(uint32_t(i), levels, used);
    }
    if (cuts_.size() != count) build_shortcut();
    if (rebuilt) pack();
}

// Splits leaf node `node` at the midpoint of its longest side, `levels` times down; every new leaf
// starts from the split leaf's trees.
void GuidingField::split(uint32_t node, uint32_t levels, size_t& used) {
    if (levels == 0 || used >= settings_.max_bytes || cuts_.size() >= (size_t(1) << 30)) return;
    const Region region = regions_[node];
    const Vec3 extent = region.box.hi - region.box.lo;
    const uint32_t axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
    const float mid = 0.5f * (region.box.lo[int(axis)] + region.box.hi[int(axis)]);
    Region low{region.box, region.depth + 1}, high{region.box, region.depth + 1};
    low.box.hi[int(axis)] = mid;
    high.box.lo[int(axis)] = mid;
    Cut low_cut, high_cut;
    low_cut.leaf = cuts_[node].leaf;  // the low half keeps the leaf, the high half gets a copy
    high_cut.leaf = uint32_t(leaves_.size());
    const Leaf copy = leaves_[low_cut.leaf];
    used += copy.bytes() + 2 * (sizeof(Cut) + sizeof(Region));
    leaves_.push_back(copy);
    const uint32_t first = uint32_t(cuts_.size());
    cuts_[node] = Cut{mid, first, 0u, axis};
    cuts_.push_back(low_cut);
    cuts_.push_back(high_cut);
    regions_.push_back(low);
    regions_.push_back(high);
    split(first, levels - 1, used);
    split(first + 1, levels - 1, used);
}

size_t GuidingField::leaves() const { return leaves_.size(); }

double GuidingField::mean_fraction(size_t& sides) const {
    double sum = 0.0;
    sides = 0;
    for (const Leaf& l : leaves_)
        for (const DirectionalTree& t : l.sampling)
            if (t.usable() && t.fraction() >= 0.f) {
                sum += t.fraction();
                ++sides;
            }
    return sides ? sum / double(sides) : 0.0;
}

size_t GuidingField::bytes() const {
    size_t n = cuts_.size() * (sizeof(Cut) + sizeof(Region)) + shortcut_.size() * sizeof(uint32_t) +
               packed_sides_.size() * sizeof(PackedSide) + packed_nodes_.size() * sizeof(DirectionalNode);
    for (const Leaf& l : leaves_) n += l.bytes();
    return n;
}

}  // namespace adrrs
