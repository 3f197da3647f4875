#include "core/CellStencil.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace aniso {

CellStencil::CellStencil(double cellSize, double radius) {
    if (!(cellSize > 0) || !(radius >= 0) || !std::isfinite(radius / cellSize))
        throw std::invalid_argument("CellStencil: need a positive cell size and a finite radius >= 0");
    const double rho = radius / cellSize;             // the radius in cells
    if (rho > 64) throw std::invalid_argument("CellStencil: radius of more than 64 cells");
    const double limit = rho * rho * (1 + 1e-6);      // allowed g_x^2 + g_y^2 + g_z^2
    const std::int64_t reach = std::int64_t(std::floor(rho * (1 + 1e-6))) + 1;  // largest |d| in a row
    for (std::int64_t dk = -reach; dk <= reach; ++dk) {
        for (std::int64_t dj = -reach; dj <= reach; ++dj) {
            const double gk = double(std::max<std::int64_t>(0, std::abs(dk) - 1));
            const double gj = double(std::max<std::int64_t>(0, std::abs(dj) - 1));
            const double left = limit - gj * gj - gk * gk;  // allowed g_x^2
            if (left < 0) continue;
            mRows.push_back({dj, dk, std::int64_t(std::floor(std::sqrt(left))) + 1});
        }
    }
}

std::size_t CellStencil::cellCount() const {
    std::size_t n = 0;
    for (const Row& r : mRows) n += std::size_t(2 * r.halfWidth + 1);
    return n;
}

}  // namespace aniso
