#include "surface/EdgeCollapse.h"

#include <Eigen/Geometry>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <utility>

namespace aniso {

namespace {

using Vec3d = Eigen::Vector3d;

constexpr std::uint32_t kNone = UINT32_MAX;
constexpr double kPi = 3.14159265358979323846;
constexpr double kCellEdges = 32;  // default cell edge, in mean edge lengths of the input
// The passes: offsets of the cell grid, in cells along each axis. A vertex near a cell face in one
// pass (locked) lies inside a cell in the next.
constexpr double kPassShifts[] = {0.0, 0.5, 0.25};
constexpr std::size_t kSampleStride = 8;  // triangles sampled for the mean edge length
constexpr std::size_t kMaxValence = 64;    // a vertex with more triangles is left as it is

/// Sum of area-weighted plane quadrics: area * (n.p + d)^2 over the planes, and the areas' sum.
struct Quadric {
    double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0, c = 0, weight = 0;

    void addPlane(const Vec3d& n, double d, double area) {
        a00 += area * n.x() * n.x(), a01 += area * n.x() * n.y(), a02 += area * n.x() * n.z();
        a11 += area * n.y() * n.y(), a12 += area * n.y() * n.z(), a22 += area * n.z() * n.z();
        b0 += area * d * n.x(), b1 += area * d * n.y(), b2 += area * d * n.z();
        c += area * d * d, weight += area;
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

/// Squared error (world units^2) of the vertex at p standing for the vertices of quadrics q and r.
double squaredError(const Quadric& q, const Quadric& r, const Vec3d& p) {
    const double w = q.weight + r.weight;
    return w > 0 ? std::max(0.0, (q.at(p) + r.at(p)) / w) : 0.0;
}

/// Shape quality of a triangle from its doubled-area vector and its edges: 4 sqrt(3) area / sum of
/// squared edge lengths (1 equilateral, 0 flat).
double quality(const Vec3d& twiceArea, const Vec3d& e0, const Vec3d& e1, const Vec3d& e2) {
    const double s = e0.squaredNorm() + e1.squaredNorm() + e2.squaredNorm();
    return s > 0 ? 2 * std::sqrt(3.0) * twiceArea.norm() / s : 0.0;
}

struct HeapEntry {
    double cost;  // squared error, world units^2
    std::uint32_t vertex, stamp;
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

/// The mesh as it is being collapsed: triangles with their corner lists per vertex (corner 3 t + k
/// is vertex k of triangle t; a vertex's list links its corners, dead triangles' corners dropped
/// when met), each vertex's quadric. In a pass, the vertices of a cell are touched only by that
/// cell's task: a free vertex (its whole one-ring in its cell) and its triangles are its cell's.
class Collapser {
public:
    Collapser(const std::vector<Eigen::Vector3f>& vertices, const std::vector<Eigen::Vector3f>& normals,
              const std::vector<Triangle>& triangles, const EdgeCollapseSettings& settings)
        : positions_(vertices), normals_(normals.size() == vertices.size() ? &normals : nullptr), settings_(settings), triangles_(triangles),
          alive_(triangles.size(), 1), next_(3 * triangles.size()), head_(vertices.size(), kNone),
          quadrics_(vertices.size()), removed_(vertices.size(), 0), fixed_(vertices.size(), 0),
          everFree_(vertices.size(), 0), free_(vertices.size(), 0), queued_(vertices.size(), 0), stamp_(vertices.size(), 0),
          cell_(vertices.size(), 0) {
        for (std::size_t c = 3 * triangles.size(); c-- > 0;) {  // each list in corner order
            const std::uint32_t v = triangles[c / 3][c % 3];
            next_[c] = head_[v];
            head_[v] = std::uint32_t(c);
        }
        cosTurn_ = std::cos(settings.maxNormalTurnDegrees * kPi / 180);
        bound2_ = settings.maxError * settings.maxError;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices.size(), 4096),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t v = r.begin(); v != r.end(); ++v) initVertex(std::uint32_t(v));
                          });
    }

    /// One pass: cells of edge `cellSize` (world units), offset by `shift` cells.
    void pass(double cellSize, double shift) {
        const std::size_t n = positions_.size();
        Eigen::Vector3f lo = positions_.front();
        for (const auto& p : positions_) lo = lo.cwiseMin(p);
        std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
        keyed.reserve(n);
        for (std::size_t v = 0; v < n; ++v) {
            if (removed_[v]) continue;
            const Vec3d q = (positions_[v] - lo).cast<double>() / cellSize + Vec3d::Constant(shift);
            const auto axis = [](double x) { return std::uint64_t(std::max(0.0, std::floor(x))) & 0x1fffff; };
            keyed.emplace_back(axis(q.x()) << 42 | axis(q.y()) << 21 | axis(q.z()), std::uint32_t(v));
        }
        tbb::parallel_sort(keyed.begin(), keyed.end());
        std::vector<std::size_t> starts;
        for (std::size_t k = 0; k < keyed.size(); ++k) {
            if (k == 0 || keyed[k].first != keyed[k - 1].first) starts.push_back(k);
            cell_[keyed[k].second] = std::uint32_t(starts.size() - 1);
        }
        starts.push_back(keyed.size());
        std::vector<std::size_t> done(starts.size() - 1, 0);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, done.size(), 1),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t c = r.begin(); c != r.end(); ++c)
                                  done[c] = decimateCell(keyed, starts[c], starts[c + 1]);
                          });
        for (std::size_t d : done) collapses_ += d;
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
            if (!alive_[c / 3]) {
                *link = next_[c];
                continue;
            }
            f(c);
            link = &next_[c];
        }
    }
    std::uint32_t after(std::uint32_t c) const { return triangles_[c / 3][(c % 3 + 1) % 3]; }
    std::uint32_t before(std::uint32_t c) const { return triangles_[c / 3][(c % 3 + 2) % 3]; }

    /// The one-ring of v, sorted.
    void ring(std::uint32_t v, std::vector<std::uint32_t>& out) {
        out.clear();
        forEachCorner(v, [&](std::uint32_t c) { out.push_back(after(c)); });
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
    }

    /// v's quadric (the planes of its triangles), and whether its triangles form one fan.
    void initVertex(std::uint32_t v) {
        std::array<std::pair<std::uint32_t, std::uint32_t>, kMaxValence> edges;  // after -> before, around v
        std::size_t count = 0;
        const Vec3d p = position(v);
        for (std::uint32_t c = head_[v]; c != kNone; c = next_[c]) {
            const std::uint32_t a = after(c), b = before(c);
            const Vec3d n = (position(a) - p).cross(position(b) - p);
            const double twiceArea = n.norm();
            if (twiceArea > 0) quadrics_[v].addPlane(n / twiceArea, -n.dot(p) / twiceArea, 0.5 * twiceArea);
            if (count < kMaxValence) edges[count] = {a, b};
            ++count;
        }
        if (count > kMaxValence || count < 3) {
            fixed_[v] = 1;
            return;
        }
        const auto first = edges.begin(), last = edges.begin() + count;
        // One fan: following after -> before from the first triangle returns to it after them all.
        std::sort(first, last);
        bool oneFan = true;
        for (auto it = first + 1; it != last; ++it) oneFan = oneFan && it->first != (it - 1)->first;
        if (oneFan) {
            std::size_t steps = 0;
            std::uint32_t x = first->first;
            do {
                const auto it = std::lower_bound(first, last, std::make_pair(x, std::uint32_t(0)));
                if (it == last || it->first != x) {
                    oneFan = false;
                    break;
                }
                x = it->second;
                ++steps;
            } while (x != first->first && steps <= count);
            oneFan = oneFan && steps == count;
        }
        fixed_[v] = !oneFan;
    }

    /// The targets of free vertex u within the bound, cheapest first (ties: lower index). On a
    /// manifold fan every neighbour is the next corner of exactly one of u's triangles.
    void targets(std::uint32_t u, std::vector<std::pair<double, std::uint32_t>>& out) {
        out.clear();
        const Quadric& q = quadrics_[u];
        forEachCorner(u, [&](std::uint32_t c) {
            const std::uint32_t v = after(c);
            if (fixed_[v]) return;
            const double e = squaredError(q, quadrics_[v], position(v));
            if (e <= bound2_) out.emplace_back(e, v);
        });
        std::sort(out.begin(), out.end());
    }

    /// Queues free vertex u at the cost of its cheapest target, if it has one.
    void push(std::uint32_t u, std::vector<std::pair<double, std::uint32_t>>& scratch, Heap& heap) {
        targets(u, scratch);
        ++stamp_[u];
        queued_[u] = !scratch.empty();
        if (queued_[u]) heap.push({scratch.front().first, u, stamp_[u]});
    }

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
            if (after(c) == v || before(c) == v) alive_[c / 3] = 0;
            else triangles_[c / 3][c % 3] = v;
        });
        std::uint32_t tail = kNone;
        forEachCorner(u, [&](std::uint32_t c) { tail = c; });  // also unlinks the two dead
        if (tail != kNone) {
            next_[tail] = head_[v];
            head_[v] = head_[u];
        }
        head_[u] = kNone;
        removed_[u] = 1;
        quadrics_[v].add(quadrics_[u]);
    }

    /// The cell of vertices keyed[begin, end): its free vertices collapsed, cheapest first.
    std::size_t decimateCell(const std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed, std::size_t begin,
                             std::size_t end) {
        const std::uint32_t cell = cell_[keyed[begin].second];
        std::vector<std::uint32_t> ringU, ringV;
        for (std::size_t k = begin; k < end; ++k) {
            queued_[keyed[k].second] = 0;
            const std::uint32_t u = keyed[k].second;
            bool isFree = !fixed_[u];  // and its neighbours manifold fans in its cell
            forEachCorner(u, [&](std::uint32_t c) { isFree = isFree && cell_[after(c)] == cell && !fixed_[after(c)]; });
            free_[u] = isFree;
            everFree_[u] |= std::uint8_t(isFree);
        }
        Heap heap;
        std::vector<std::pair<double, std::uint32_t>> candidates, scratch;  // u's targets; a neighbour's
        for (std::size_t k = begin; k < end; ++k)
            if (free_[keyed[k].second]) push(keyed[k].second, candidates, heap);
        std::size_t done = 0;
        while (!heap.empty()) {
            const HeapEntry top = heap.pop_value();
            const std::uint32_t u = top.vertex;
            if (removed_[u] || top.stamp != stamp_[u]) continue;
            queued_[u] = 0;
            targets(u, candidates);
            if (candidates.empty()) continue;
            // Queued at a cost that has grown since (a neighbour absorbed others): queued again.
            if (candidates.front().first > top.cost && !heap.empty() && candidates.front().first > heap.top().cost) {
                push(u, candidates, heap);
                continue;
            }
            ring(u, ringU);
            for (const auto& [e, v] : candidates) {
                if (!canCollapse(u, v, ringU, ringV)) continue;
                collapse(u, v);
                ++done;
                // The vertices whose rings or targets changed: queued again unless they are.
                ring(v, ringV);
                ringV.push_back(v);
                for (std::uint32_t w : ringV)
                    if (cell_[w] == cell && free_[w] && !removed_[w] && !queued_[w]) push(w, scratch, heap);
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
    std::vector<std::uint8_t> removed_, fixed_, everFree_, free_, queued_;
    std::vector<std::uint32_t> stamp_, cell_;
    double cosTurn_ = 1, bound2_ = 0;
};

}  // namespace

std::vector<Triangle> collapseEdges(const std::vector<Eigen::Vector3f>& vertices,
                                    const std::vector<Eigen::Vector3f>& normals,
                                    const std::vector<Triangle>& triangles, const EdgeCollapseSettings& settings,
                                    EdgeCollapseReport* report) {
    if (report) *report = {};
    if (!(settings.maxError > 0) || triangles.empty() || vertices.empty()) return triangles;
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
    return collapser.result(report);
}

}  // namespace aniso
