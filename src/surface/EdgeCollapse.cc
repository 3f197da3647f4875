#include "surface/EdgeCollapse.h"

#include <Eigen/Geometry>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <type_traits>
#include <utility>

namespace aniso {

namespace {

using Vec3d = Eigen::Vector3d;

constexpr std::uint32_t kNone = UINT32_MAX;
constexpr std::uint32_t kNoCell = UINT32_MAX;
constexpr std::size_t kMaxTriangles = std::size_t(1) << 30;  // corners 4 t + k fit in 32 bits
constexpr double kPi = 3.14159265358979323846;
constexpr double kCellEdges = 32;  // default cell edge, in mean edge lengths of the input
// The passes: offsets of the cell grid, in cells along each axis. A vertex near a cell face in one
// pass (locked) lies inside a cell in the next.
constexpr double kPassShifts[] = {0.0, 0.5, 0.25};
static_assert(std::size(kPassShifts) < 4, "the cells' clocks keep the pass in two bits");
constexpr std::size_t kSampleStride = 8;  // triangles sampled for the mean edge length
constexpr std::size_t kMaxValence = 64;    // a vertex with more triangles is left as it is

/// Sum of area-weighted plane quadrics: area * (n.p + d)^2 over the planes, and the areas' sum.
struct Quadric {
    double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0, c = 0, weight = 0;

    /// The plane through p of normal m (any length > 0: twice the triangle's area), weighted by
    /// the triangle's area |m| / 2: (area / |m|^2) (m.x - m.p)^2 = (m.x - m.p)^2 / (2 |m|).
    void addTriangle(const Vec3d& m, const Vec3d& p) {
        const double length = m.norm(), s = 0.5 / length, d = -m.dot(p);
        const Vec3d sm = s * m;
        a00 += sm.x() * m.x(), a01 += sm.x() * m.y(), a02 += sm.x() * m.z();
        a11 += sm.y() * m.y(), a12 += sm.y() * m.z(), a22 += sm.z() * m.z();
        b0 += d * sm.x(), b1 += d * sm.y(), b2 += d * sm.z();
        c += d * d * s, weight += 0.5 * length;
    }
    void add(const Quadric& q) {
        a00 += q.a00, a01 += q.a01, a02 += q.a02, a11 += q.a11, a12 += q.a12, a22 += q.a22;
        b0 += q.b0, b1 += q.b1, b2 += q.b2, c += q.c, weight += q.weight;
    }
    /// sum area * (n.p + d)^2, world units^4.
    double at(const Vec3d& p) const {
        const double x = p.x(), y = p.y(), z = p.z();
        return a00 * x * x + a11 * y * y + a22 * z * z + 2 * (a01 * x * y + a02 * x * z + a12 * y * z) +
               2 * (b0 * x + b1 * y + b2 * z) + c;
    }
};

/// Squared error (world units^2) of the vertex at p standing for the vertices of quadrics q and r,
/// rAtP = r.at(p) (a vertex's own quadric at its own position, kept per vertex).
double squaredError(const Quadric& q, const Quadric& r, double rAtP, const Vec3d& p) {
    const double w = q.weight + r.weight;
    return w > 0 ? std::max(0.0, (q.at(p) + rAtP) / w) : 0.0;
}

/// Shape quality of a triangle from its doubled-area vector and its edges: 4 sqrt(3) area / sum of
/// squared edge lengths (1 equilateral, 0 flat).
double quality(const Vec3d& twiceArea, const Vec3d& e0, const Vec3d& e1, const Vec3d& e2) {
    const double s = e0.squaredNorm() + e1.squaredNorm() + e2.squaredNorm();
    return s > 0 ? 2 * std::sqrt(3.0) * twiceArea.norm() / s : 0.0;
}

struct HeapEntry {
    double cost;  // squared error, world units^2
    std::uint32_t vertex;  // queued at most once (queued_), so never stale
    bool operator>(const HeapEntry& o) const { return cost != o.cost ? cost > o.cost : vertex > o.vertex; }
};
/// A min-heap of entries (std::priority_queue with a pop that returns the top).
struct Heap : std::priority_queue<HeapEntry, std::vector<HeapEntry>, std::greater<HeapEntry>> {
    HeapEntry pop_value() {
        const HeapEntry e = top();
        pop();
        return e;
    }
};

/// The mesh as it is being collapsed: triangles with their corner lists per vertex (corner 4 t + k
/// is vertex k < 3 of triangle t: shifts, not divisions by 3; a vertex's list links its corners,
/// dead triangles' corners dropped when met), each vertex's quadric. In a pass, the vertices of a
/// cell are touched only by that cell's task: a free vertex (its whole one-ring in its cell) and
/// its triangles are its cell's.
class Collapser {
public:
    Collapser(const std::vector<Eigen::Vector3f>& vertices, const std::vector<Eigen::Vector3f>& normals,
              const std::vector<Triangle>& triangles, const EdgeCollapseSettings& settings)
        : positions_(vertices), normals_(normals.size() == vertices.size() ? &normals : nullptr), settings_(settings), triangles_(triangles),
          alive_(triangles.size(), 1), next_(3 * triangles.size()), head_(vertices.size(), kNone),
          quadrics_(vertices.size()), selfError_(vertices.size(), 0), removed_(vertices.size(), 0), fixed_(vertices.size(), 0),
          everFree_(vertices.size(), 0), free_(vertices.size(), 0), queued_(vertices.size(), 0),
          settledAt_(vertices.size(), 0), changedAt_(vertices.size(), 0),
          cell_(vertices.size(), 0) {
        for (std::size_t c = 4 * triangles.size(); c-- > 0;) {  // each list in corner order
            if ((c & 3) == 3) continue;
            const std::uint32_t v = triangles[c >> 2][c & 3];
            next_[slot(c)] = head_[v];
            head_[v] = std::uint32_t(c);
        }
        lo_ = hi_ = vertices.front();
        for (const auto& p : vertices) lo_ = lo_.cwiseMin(p), hi_ = hi_.cwiseMax(p);
        cosTurn_ = std::cos(settings.maxNormalTurnDegrees * kPi / 180);
        bound2_ = settings.maxError * settings.maxError;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices.size(), 4096),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t v = r.begin(); v != r.end(); ++v) initVertex(std::uint32_t(v));
                          });
    }

    /// One pass: cells of edge `cellSize` (world units), offset by `shift` cells.
    void pass(double cellSize, double shift) {
        const std::uint32_t n = std::uint32_t(positions_.size());
        unsettleChanged();
        const auto axis = [&](float x, float lo) {  // x >= lo: truncation is the floor
            return std::uint64_t(std::max(0.0, double(x - lo) / cellSize + shift));
        };
        std::array<std::uint64_t, 3> dims;
        for (int a = 0; a < 3; ++a) dims[a] = axis(hi_[a], lo_[a]) + 1;  // axis() is monotonic
        if (dims[0] * dims[1] * dims[2] > std::max<std::uint64_t>(n, 1 << 16) ||
            dims[0] > 0x1fffff || dims[1] > 0x1fffff || dims[2] > 0x1fffff)
            dims = {0x200000, 0x200000, 0x200000};  // sparse: cells by sorting their keys
        const bool dense = dims[0] < 0x200000;
        // cell_[v]: v's cell (its index in the dense grid, or its rank among the keys); kNoCell: removed.
        std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(dense ? 0 : n);  // sparse: key, vertex
        tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, n, 8192), [&](const tbb::blocked_range<std::uint32_t>& r) {
            for (std::uint32_t v = r.begin(); v != r.end(); ++v) {
                if (removed_[v]) {
                    cell_[v] = kNoCell;
                    if (!dense) keyed[v] = {UINT64_MAX, v};
                    continue;
                }
                const Eigen::Vector3f& p = positions_[v];
                const std::uint64_t x = axis(p.x(), lo_.x()) & 0x1fffff, y = axis(p.y(), lo_.y()) & 0x1fffff,
                                    z = axis(p.z(), lo_.z()) & 0x1fffff;
                if (dense) cell_[v] = std::uint32_t((x * dims[1] + y) * dims[2] + z);
                else keyed[v] = {x << 42 | y << 21 | z, v};
            }
        });
        // The live vertices grouped by cell, each cell's in index order: order_[starts[c], starts[c + 1]).
        std::vector<std::uint32_t> starts;
        order_.clear();
        if (dense) {
            std::vector<std::uint32_t> count(dims[0] * dims[1] * dims[2] + 1, 0);
            for (std::uint32_t v = 0; v < n; ++v)
                if (cell_[v] != kNoCell) ++count[cell_[v] + 1];
            for (std::size_t c = 0; c + 1 < count.size(); ++c) {
                if (count[c + 1] > 0) starts.push_back(count[c]);
                count[c + 1] += count[c];
            }
            starts.push_back(count.back());
            order_.resize(count.back());
            for (std::uint32_t v = 0; v < n; ++v)
                if (cell_[v] != kNoCell) order_[count[cell_[v]]++] = v;
        } else {
            tbb::parallel_sort(keyed.begin(), keyed.end());  // the removed last
            while (!keyed.empty() && keyed.back().first == UINT64_MAX) keyed.pop_back();
            for (std::size_t k = 0; k < keyed.size(); ++k) {
                if (k == 0 || keyed[k].first != keyed[k - 1].first) starts.push_back(std::uint32_t(k));
                order_.push_back(keyed[k].second);
                cell_[keyed[k].second] = std::uint32_t(starts.size() - 1);
            }
            starts.push_back(std::uint32_t(keyed.size()));
        }
        std::vector<std::size_t> done(starts.size() - 1, 0);
        ++passIndex_;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, done.size(), 1),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t c = r.begin(); c != r.end(); ++c)
                                  done[c] = decimateCell(starts[c], starts[c + 1]);
                          });
        for (std::size_t d : done) collapses_ += d;
    }

    /// A settled vertex (its last evaluation found no collapse) is evaluated again only when it
    /// or a neighbour changed since (its triangles, ring or quadric: all a collapse's outcome
    /// depends on). Between passes.
    void unsettleChanged() {
        tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, std::uint32_t(positions_.size()), 8192),
                          [&](const tbb::blocked_range<std::uint32_t>& r) {
                              for (std::uint32_t u = r.begin(); u != r.end(); ++u) {
                                  const std::uint32_t at = settledAt_[u];
                                  if (!at || removed_[u]) continue;
                                  bool changed = changedAt_[u] > at;
                                  forEachCorner(u, [&](std::uint32_t c) {
                                      changed = changed || changedAt_[after(c)] > at;
                                  });
                                  if (changed) settledAt_[u] = 0;
                              }
                          });
    }

    /// Frees what only the passes use (the result needs triangles_, alive_, removed_, everFree_).
    void releasePassState() {
        const auto release = [](auto& v) { std::remove_reference_t<decltype(v)>().swap(v); };
        release(next_), release(head_), release(quadrics_), release(selfError_), release(fixed_), release(free_);
        release(queued_), release(settledAt_), release(changedAt_), release(cell_), release(order_);
    }

    std::vector<Triangle> result(EdgeCollapseReport* report) const {
        std::vector<Triangle> out;
        for (std::size_t t = 0; t < triangles_.size(); ++t)
            if (alive_[t]) out.push_back(triangles_[t]);
        if (report) {
            report->collapses = collapses_;
            report->lockedVertices = 0;
            for (std::size_t v = 0; v < positions_.size(); ++v) report->lockedVertices += !removed_[v] && !everFree_[v];
        }
        return out;
    }

private:
    Vec3d position(std::uint32_t v) const { return positions_[v].cast<double>(); }

    /// f(corner) for every corner of v's live triangles; unlinks the dead ones met.
    template <typename F>
    void forEachCorner(std::uint32_t v, const F& f) {
        std::uint32_t* link = &head_[v];
        while (*link != kNone) {
            const std::uint32_t c = *link;
            if (!alive_[c >> 2]) {
                *link = next_[slot(c)];
                continue;
            }
            f(c);
            link = &next_[slot(c)];
        }
    }
    static std::size_t slot(std::uint32_t c) { return c - (c >> 2); }  // 3 t + k: next_ of corner c
    std::uint32_t after(std::uint32_t c) const { return triangles_[c >> 2][(c & 3) == 2 ? 0 : (c & 3) + 1]; }
    std::uint32_t before(std::uint32_t c) const { return triangles_[c >> 2][(c & 3) == 0 ? 2 : (c & 3) - 1]; }

    /// The one-ring of v, sorted.
    void ring(std::uint32_t v, std::vector<std::uint32_t>& out) {
        out.clear();
        forEachCorner(v, [&](std::uint32_t c) { out.push_back(after(c)); });
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
    }

    /// v's quadric (the planes of its triangles), and whether its triangles form one fan.
    void initVertex(std::uint32_t v) {
        std::uint32_t afterOf[kMaxValence], beforeOf[kMaxValence];  // the edges after -> before around v
        std::size_t count = 0;
        const Vec3d p = position(v);
        Quadric q;
        for (std::uint32_t c = head_[v]; c != kNone; c = next_[slot(c)]) {
            const std::uint32_t a = after(c), b = before(c);
            const Vec3d n = (position(a) - p).cross(position(b) - p);  // twice the area
            if (n.squaredNorm() > 0) q.addTriangle(n, p);
            if (count < kMaxValence) afterOf[count] = a, beforeOf[count] = b;
            ++count;
        }
        quadrics_[v] = q;
        selfError_[v] = q.at(p);
        if (count > kMaxValence || count < 3) {
            fixed_[v] = 1;
            return;
        }
        // One fan: following after -> before from a triangle returns to it after them all (then
        // no two triangles share their after vertex either: the walk visits `count` distinct ones).
        std::size_t steps = 0;
        std::uint32_t x = afterOf[0];
        do {
            std::size_t k = 0;
            while (k < count && afterOf[k] != x) ++k;
            if (k == count) break;
            x = beforeOf[k];
            ++steps;
        } while (x != afterOf[0] && steps <= count);
        const bool oneFan = x == afterOf[0] && steps == count;
        fixed_[v] = !oneFan;
    }

    /// f(e, v) for every target v of free vertex u within the bound, e the squared error of
    /// u -> v. On a manifold fan every neighbour is the next corner of exactly one of u's triangles.
    template <typename F>
    void forEachTarget(std::uint32_t u, const F& f) {
        const Quadric& q = quadrics_[u];
        forEachCorner(u, [&](std::uint32_t c) {
            const std::uint32_t v = after(c);
            if (fixed_[v]) return;
            const double e = squaredError(q, quadrics_[v], selfError_[v], position(v));
            if (e <= bound2_) f(e, v);
        });
    }

    /// The targets of free vertex u within the bound, cheapest first (ties: lower index).
    void targets(std::uint32_t u, std::vector<std::pair<double, std::uint32_t>>& out) {
        out.clear();
        forEachTarget(u, [&](double e, std::uint32_t v) { out.emplace_back(e, v); });
        std::sort(out.begin(), out.end());
    }

    /// The cost of u's cheapest target within the bound, or a negative value (targets(u)'s first,
    /// without the list).
    double cheapest(std::uint32_t u) {
        double best = -1;
        forEachTarget(u, [&](double e, std::uint32_t) { best = best < 0 || e < best ? e : best; });
        return best;
    }

    /// Queues free vertex u at `cost` (its cheapest target's; negative: none).
    void push(std::uint32_t u, double cost, Heap& heap, std::uint32_t now) {
        queued_[u] = cost >= 0;
        settledAt_[u] = queued_[u] ? 0 : now;
        if (queued_[u]) heap.push({cost, u});
    }
    void push(std::uint32_t u, Heap& heap, std::uint32_t now) { push(u, cheapest(u), heap, now); }

    /// Whether u -> v keeps the mesh a manifold with sound triangles (ringU: u's one-ring).
    bool canCollapse(std::uint32_t u, std::uint32_t v, const std::vector<std::uint32_t>& ringU,
                     std::vector<std::uint32_t>& ringV) {
        std::uint32_t opposite[2] = {kNone, kNone};
        int shared = 0;
        forEachCorner(u, [&](std::uint32_t c) {
            if (after(c) == v || before(c) == v) {
                if (shared < 2) opposite[shared] = after(c) == v ? before(c) : after(c);
                ++shared;
            }
        });
        if (shared != 2 || opposite[0] == opposite[1]) return false;
        // Link condition: the one-rings of u and v share exactly the two opposite vertices.
        ring(v, ringV);
        std::size_t common = 0;
        for (std::size_t i = 0, j = 0; i < ringU.size() && j < ringV.size();) {
            if (ringU[i] < ringV[j]) ++i;
            else if (ringV[j] < ringU[i]) ++j;
            else ++common, ++i, ++j;
        }
        if (common != 2) return false;
        // Valences stay >= 3 (a tetrahedron, a droplet's last vertices, is never collapsed).
        if (ringU.size() + ringV.size() < 7) return false;
        for (std::uint32_t o : opposite) {
            std::size_t valence = 0;
            forEachCorner(o, [&](std::uint32_t) { ++valence; });
            if (valence <= 3) return false;
        }
        // The triangles that move: no flip, no turn beyond the limit, not facing against their
        // vertices' normals, not made thin.
        const Vec3d pu = position(u), pv = position(v);
        bool sound = true;
        forEachCorner(u, [&](std::uint32_t c) {
            const std::uint32_t a = after(c), b = before(c);
            if (!sound || a == v || b == v) return;
            const Vec3d pa = position(a), pb = position(b);
            const Vec3d n0 = (pa - pu).cross(pb - pu), n1 = (pa - pv).cross(pb - pv);
            if (n1.dot(n0) < cosTurn_ * n1.norm() * n0.norm() || !(n1.squaredNorm() > 0)) sound = false;
            else if (normals_ && n1.dot(((*normals_)[v] + (*normals_)[a] + (*normals_)[b]).cast<double>()) <= 0)
                sound = false;
            else {
                const double q1 = quality(n1, pa - pv, pb - pa, pv - pb);
                if (q1 < settings_.minTriangleQuality && q1 < quality(n0, pa - pu, pb - pa, pu - pb)) sound = false;
            }
        });
        return sound;
    }

    /// u -> v: u's triangles on v die, the others take v for u; v takes u's quadric.
    void collapse(std::uint32_t u, std::uint32_t v) {
        forEachCorner(u, [&](std::uint32_t c) {
            if (after(c) == v || before(c) == v) alive_[c >> 2] = 0;
            else triangles_[c >> 2][c & 3] = v;
        });
        std::uint32_t tail = kNone;
        forEachCorner(u, [&](std::uint32_t c) { tail = c; });  // also unlinks the two dead
        if (tail != kNone) {
            next_[slot(tail)] = head_[v];
            head_[v] = head_[u];
        }
        head_[u] = kNone;
        removed_[u] = 1;
        quadrics_[v].add(quadrics_[u]);
        selfError_[v] = quadrics_[v].at(position(v));
    }

    /// The cell of vertices order_[begin, end): its free vertices collapsed, cheapest first.
    std::size_t decimateCell(std::size_t begin, std::size_t end) {
        const std::vector<std::uint32_t>& keyed = order_;
        const std::uint32_t cell = cell_[keyed[begin]];
        std::vector<std::uint32_t> ringU, ringV;
        for (std::size_t k = begin; k < end; ++k) {
            queued_[keyed[k]] = 0;
            const std::uint32_t u = keyed[k];
            bool isFree = !fixed_[u];  // and its neighbours manifold fans in its cell
            forEachCorner(u, [&](std::uint32_t c) { isFree = isFree && cell_[after(c)] == cell && !fixed_[after(c)]; });
            free_[u] = isFree;
            everFree_[u] |= std::uint8_t(isFree);
        }
        Heap heap;
        std::vector<std::pair<double, std::uint32_t>> candidates;  // u's targets
        // The cell's clock: the pass in the top bits, its collapses so far below. A vertex's
        // changes in a pass come only from its cell's task when it is free there (its ring is
        // in the cell), so the times of a settled vertex and of its neighbours' changes compare.
        std::uint32_t now = std::uint32_t(passIndex_) << 30;  // passes 1, 2, 3
        for (std::size_t k = begin; k < end; ++k)
            if (free_[keyed[k]] && !settledAt_[keyed[k]]) push(keyed[k], heap, now);
        std::size_t done = 0;
        while (!heap.empty()) {
            const HeapEntry top = heap.pop_value();
            const std::uint32_t u = top.vertex;
            if (removed_[u]) continue;
            queued_[u] = 0;
            targets(u, candidates);
            settledAt_[u] = now;  // unless it collapses or is queued again below
            if (candidates.empty()) continue;
            // Queued at a cost that has grown since (a neighbour absorbed others): queued again.
            if (candidates.front().first > top.cost && !heap.empty() && candidates.front().first > heap.top().cost) {
                push(u, candidates.front().first, heap, now);
                continue;
            }
            ring(u, ringU);
            for (const auto& [e, v] : candidates) {
                if (!canCollapse(u, v, ringU, ringV)) continue;
                collapse(u, v);
                ++now;
                for (std::uint32_t w : ringU) changedAt_[w] = now;  // v among them
                ++done;
                // The vertices whose rings or targets changed: queued again unless they are.
                ring(v, ringV);
                ringV.push_back(v);
                for (std::uint32_t w : ringV)
                    if (cell_[w] == cell && free_[w] && !removed_[w] && !queued_[w]) push(w, heap, now);
                break;
            }
        }
        return done;
    }

    const std::vector<Eigen::Vector3f>& positions_;
    const std::vector<Eigen::Vector3f>* normals_;  // nullptr: none
    const EdgeCollapseSettings settings_;
    std::size_t collapses_ = 0;
    std::vector<Triangle> triangles_;
    std::vector<std::uint8_t> alive_;
    std::vector<std::uint32_t> next_, head_;
    std::vector<Quadric> quadrics_;
    std::vector<double> selfError_;  // quadrics_[v].at(position(v)), world units^4
    std::vector<std::uint8_t> removed_, fixed_, everFree_, free_, queued_;
    // settledAt_: when a free vertex was last evaluated and no collapse found (0: not settled);
    // changedAt_: when its triangles, ring or quadric last changed (the cells' clocks).
    std::vector<std::uint32_t> settledAt_, changedAt_;
    int passIndex_ = 0;
    std::vector<std::uint32_t> cell_;  // the cell of each vertex in the pass
    std::vector<std::uint32_t> order_;  // the pass's vertices grouped by cell
    Eigen::Vector3f lo_, hi_;           // the bounds of the vertices, world units
    double cosTurn_ = 1, bound2_ = 0;
};

}  // namespace

std::vector<Triangle> collapseEdges(const std::vector<Eigen::Vector3f>& vertices,
                                    const std::vector<Eigen::Vector3f>& normals,
                                    const std::vector<Triangle>& triangles, const EdgeCollapseSettings& settings,
                                    EdgeCollapseReport* report) {
    if (report) *report = {};
    if (!(settings.maxError > 0) || triangles.empty() || vertices.empty() || triangles.size() >= kMaxTriangles)
        return triangles;
    double cellSize = settings.cellSize;
    if (!(cellSize > 0)) {
        double sum = 0;
        std::size_t count = 0;
        for (std::size_t t = 0; t < triangles.size(); t += kSampleStride)
            for (int k = 0; k < 3; ++k, ++count)
                sum += (vertices[triangles[t][std::size_t(k)]] - vertices[triangles[t][std::size_t(k + 1) % 3]]).cast<double>().norm();
        cellSize = kCellEdges * sum / double(count);
        if (!(cellSize > 0)) return triangles;
    }
    Collapser collapser(vertices, normals, triangles, settings);
    for (double shift : kPassShifts) collapser.pass(cellSize, shift);
    collapser.releasePassState();
    return collapser.result(report);
}

}  // namespace aniso
