#include "relsph/neighbours.hpp"

#include "relsph/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "relsph/error.hpp"
#include "relsph/particles.hpp"

namespace relsph {

void NeighbourList::build(int D, const double* const* positions, Index n, const double* scale,
                          SupportShape shape, double support_radius, double skin, bool half, const double* size) {
  if (D < 1 || D > 3) throw Error("neighbour search: dimension must be 1, 2 or 3, got " + std::to_string(D));
  if (n >= (Index(1) << 31)) throw Error("neighbour search: at most 2^31 - 1 particles, got " + std::to_string(n));
  D_ = D;
  n_ = n;
  half_ = half;
  for (int k = 0; k < D; ++k) scale_[k] = scale[k];
  const double R = support_radius * (1.0 + skin);
  max_shift_ = 0.5 * support_radius * skin;
  support_radius_ = support_radius;
  ++builds_;
  double size_max = 1.0;
  if (size) {
    anchor_size_.assign(size, size + n);
    size_max = 0.0;
    for (Index i = 0; i < n; ++i) {
      if (!(size[i] > 0.0) || !std::isfinite(size[i]))
        throw Error("neighbour search: particle " + std::to_string(i) + " has a smoothing-length factor " +
                    std::to_string(size[i]) + " (must be finite and > 0)");
      size_max = std::max(size_max, size[i]);
    }
  } else {
    anchor_size_.clear();
  }

  anchor_.resize(static_cast<std::size_t>(D) * n);
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int k = 0; k < D; ++k) {
    const double inv = 1.0 / scale[k];
    double mn = std::numeric_limits<double>::infinity(), mx = -mn;
    double* a = anchor_.data() + k * n;
#pragma omp parallel for reduction(min : mn) reduction(max : mx) if (n > kParallelMin)
    for (Index i = 0; i < n; ++i) {
      a[i] = positions[k][i] * inv;
      mn = std::min(mn, a[i]);
      mx = std::max(mx, a[i]);
    }
    if (n > 0 && !(std::isfinite(mn) && std::isfinite(mx)))
      throw Error("neighbour search: non-finite particle position on axis " + std::to_string(k));
    lo[k] = mn;
    hi[k] = mx;
  }
  offsets_.assign(n + 1, 0);
  indices_.clear();
  if (n == 0) return;

  // Cells of side >= R, so every pair inside R lies in adjacent cells. A very sparse set
  // (a far outlier) would make the grid huge: widen the cells until it has O(n) of them.
  double cell = R * size_max;  // a pair is listed within R (s_a + s_b)/2 <= R max s
  Index dims[3] = {1, 1, 1};
  for (;;) {
    double total = 1.0;
    for (int k = 0; k < D; ++k) {
      dims[k] = static_cast<Index>(std::floor((hi[k] - lo[k]) / cell)) + 1;
      total *= static_cast<double>(dims[k]);
    }
    if (total <= 8.0 * static_cast<double>(n) + 64.0 && total < 2147483647.0) break;  // 32-bit cell ids
    cell *= 1.5;
  }
  Index ncell = 1;
  for (int k = 0; k < D; ++k) ncell *= dims[k];

  particle_cell_.resize(n);
  const double inv_cell = 1.0 / cell;
#pragma omp parallel for if (n > kParallelMin)
  for (Index i = 0; i < n; ++i) {
    Index c = 0;
    for (int k = D - 1; k >= 0; --k) {
      Index ck = static_cast<Index>((anchor_[k * n + i] - lo[k]) * inv_cell);
      ck = std::min(std::max<Index>(ck, 0), dims[k] - 1);
      c = c * dims[k] + ck;
    }
    particle_cell_[i] = static_cast<std::int32_t>(c);
  }
  // Counting sort of particles by cell.
  cell_start_.assign(ncell + 1, 0);
  for (Index i = 0; i < n; ++i) ++cell_start_[particle_cell_[i] + 1];
  for (Index c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_particles_.resize(n);
  {
    std::vector<Index>& fill = cell_fill_;  // kept between builds: no allocation per rebuild
    fill.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (Index i = 0; i < n; ++i) cell_particles_[fill[particle_cell_[i]]++] = static_cast<std::int32_t>(i);
  }

  // Coordinates copied in cell order, so the inner loop below reads memory contiguously.
  sorted_.resize(static_cast<std::size_t>(D) * n);
#pragma omp parallel for if (n > kParallelMin)
  for (Index p = 0; p < n; ++p)
    for (int k = 0; k < D; ++k) sorted_[k * n + p] = anchor_[k * n + cell_particles_[p]];
  if (size) {
    sorted_size_.resize(n);
    for (Index p = 0; p < n; ++p) sorted_size_[p] = size[cell_particles_[p]];
  }
  const double* srt_size = size ? sorted_size_.data() : nullptr;

  const double R2 = R * R;
  const bool cylinder = shape == SupportShape::Cylinder;
  const int Dp = cylinder ? D - 1 : D;  // axes inside the radial test
  // Visit the 3^D cells around particle i and call action(j) for each j inside R_list.
  // Visit the 3^D cells around particle i and write every j inside R_list to out (room for all
  // candidates); returns how many. The distances of a run of candidates are computed in one
  // vectorised loop, and the accepted ones are kept without a branch (the test is true for a
  // third of the candidates, at random).
  constexpr int kBlock = 64;
  const double* srt = sorted_.data();
  const std::int32_t* cp = cell_particles_.data();
  auto visit = [&](Index i, Neighbour* out) {
    Index count = 0;
    double xi[3] = {0, 0, 0};
    for (int k = 0; k < D; ++k) xi[k] = anchor_[k * n + i];
    const double half_R_i = size ? 0.5 * R * size[i] : 0.0;
    Index ci[3] = {0, 0, 0};
    Index c = particle_cell_[i];
    for (int k = 0; k < D; ++k) {
      ci[k] = c % dims[k];
      c /= dims[k];
    }
    const Index lo0 = std::max<Index>(ci[0] - 1, 0), hi0 = std::min<Index>(ci[0] + 1, dims[0] - 1);
    const Index lo1 = D > 1 ? std::max<Index>(ci[1] - 1, 0) : 0, hi1 = D > 1 ? std::min<Index>(ci[1] + 1, dims[1] - 1) : 0;
    const Index lo2 = D > 2 ? std::max<Index>(ci[2] - 1, 0) : 0, hi2 = D > 2 ? std::min<Index>(ci[2] + 1, dims[2] - 1) : 0;
    for (Index c2 = lo2; c2 <= hi2; ++c2)
      for (Index c1 = lo1; c1 <= hi1; ++c1) {
        const Index row = (c2 * dims[1] + c1) * dims[0];
        auto candidates = [&](Index p, Index end) {
          double r2[kBlock];
          while (p < end) {
            const int m = static_cast<int>(std::min<Index>(kBlock, end - p));
            if (srt_size) {
              // Variable support: the pair's radius R (s_i + s_j)/2; r2 is kept relative to it.
#pragma omp simd
              for (int t = 0; t < m; ++t) {
                const double Rt = half_R_i + 0.5 * R * srt_size[p + t];
                double s = 0.0;
                for (int k = 0; k < Dp; ++k) {
                  const double d = xi[k] - srt[k * n + p + t];
                  s += d * d;
                }
                if (cylinder) s = std::abs(xi[D - 1] - srt[(D - 1) * n + p + t]) >= Rt ? Rt * Rt : s;
                r2[t] = s < Rt * Rt ? 0.0 : R2;  // the acceptance test below, exact
              }
            } else {
#pragma omp simd
            for (int t = 0; t < m; ++t) {
              double s = 0.0;
              for (int k = 0; k < Dp; ++k) {
                const double d = xi[k] - srt[k * n + p + t];
                s += d * d;
              }
              if (cylinder) s = std::abs(xi[D - 1] - srt[(D - 1) * n + p + t]) >= R ? R2 : s;
              r2[t] = s;
            }
            }
            for (int t = 0; t < m; ++t) {
              const Neighbour j = cp[p + t];
              out[count] = j;
              count += (r2[t] < R2) & (half || j != i);
            }
            p += m;
          }
        };
        if (!half) {
          // cells c0 = lo0..hi0 of one row are adjacent in cell order: one contiguous range
          candidates(cell_start_[row + lo0], cell_start_[row + hi0 + 1]);
          continue;
        }
        // Half list: only j > i. A cell lists its particles in ascending index (counting sort),
        // so a cell whose last index is <= i is skipped whole and the others start after i.
        for (Index c0 = lo0; c0 <= hi0; ++c0) {
          const Index begin = cell_start_[row + c0], end = cell_start_[row + c0 + 1];
          if (begin == end || cell_particles_[end - 1] <= i) continue;
          Index p = begin;
          if (cell_particles_[p] <= i)
            p = std::upper_bound(cell_particles_.begin() + begin, cell_particles_.begin() + end, i) -
                cell_particles_.begin();
          candidates(p, end);
        }
      }
    return count;
  };
  // Room for the list without a reallocation (which would briefly hold the list twice): an
  // upper bound, every candidate pair of adjacent cells. Reserving does not touch the memory,
  // so only what the list fills becomes resident.
  Index max_pop = 0;
  {
    std::size_t candidates = 0;
    for (Index c = 0; c < ncell; ++c) {
      const Index pop = cell_start_[c + 1] - cell_start_[c];
      if (pop == 0) continue;
      max_pop = std::max(max_pop, pop);
      Index cc[3] = {0, 0, 0}, rest = c;
      for (int k = 0; k < D; ++k) {
        cc[k] = rest % dims[k];
        rest /= dims[k];
      }
      Index around = 0;
      for (Index c2 = std::max<Index>(cc[2] - 1, 0); c2 <= std::min<Index>(cc[2] + 1, dims[2] - 1); ++c2)
        for (Index c1 = std::max<Index>(cc[1] - 1, 0); c1 <= std::min<Index>(cc[1] + 1, dims[1] - 1); ++c1) {
          const Index row = (c2 * dims[1] + c1) * dims[0];
          around += cell_start_[row + std::min<Index>(cc[0] + 1, dims[0] - 1) + 1] -
                    cell_start_[row + std::max<Index>(cc[0] - 1, 0)];
        }
      candidates += static_cast<std::size_t>(pop) * static_cast<std::size_t>(around - 1);
    }
    indices_.clear();
    indices_.reserve(half ? candidates / 2 : candidates);
  }
  // One visit per particle: each thread fills its own contiguous range of particles; thread 0
  // straight into the list, the others into private buffers appended in order afterwards
  // (deterministic CSR; one thread needs no buffer and no copy).
  std::vector<std::vector<Neighbour>>& buffers = thread_buffers_;
#pragma omp parallel if (n > kParallelMin)
  {
#pragma omp single
    {
      if (buffers.size() != static_cast<std::size_t>(omp_get_num_threads())) buffers.resize(omp_get_num_threads());
      row_buffers_.resize(omp_get_num_threads());
    }
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const Index lo_i = n * t / nt, hi_i = n * (t + 1) / nt;
    std::vector<Neighbour>& buf = t == 0 ? indices_ : buffers[t];
    if (t > 0) buf.clear();
    std::vector<Neighbour>& row = row_buffers_[t];  // one particle's candidates (kept between builds)
    const std::size_t most = static_cast<std::size_t>(max_pop) * (D == 1 ? 3 : (D == 2 ? 9 : 27));
    if (row.size() < most) row.resize(most);
    for (Index i = lo_i; i < hi_i; ++i) {
      const Index count = visit(i, row.data());
      buf.insert(buf.end(), row.data(), row.data() + count);
      offsets_[i + 1] = static_cast<Index>(buf.size());
    }
    if (nt > 1) {
#pragma omp barrier
#pragma omp single
      {
        Index base = 0;
        for (int q = 0; q < nt; ++q) {
          const Index lo_q = n * q / nt, hi_q = n * (q + 1) / nt;
          for (Index i = lo_q; i < hi_q; ++i) offsets_[i + 1] += base;
          base += static_cast<Index>(q == 0 ? indices_.size() : buffers[q].size());
        }
        indices_.resize(base);
      }
      if (t > 0) std::copy(buf.begin(), buf.end(), indices_.begin() + offsets_[lo_i]);
    }
  }
}

std::size_t NeighbourList::bytes() const {
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  std::size_t total = indices_.size() * sizeof(Neighbour);  // reserved but untouched: not resident
  for (const auto& t : thread_buffers_) total += b(t);
  for (const auto& t : row_buffers_) total += b(t);
  return total + b(offsets_) + b(anchor_) + b(sorted_) + b(cell_start_) + b(cell_particles_) + b(particle_cell_) +
         b(cell_fill_);
}

namespace {
/// The bits of v spread to every D-th bit of a 64-bit key (v < 2^(64/D)).
std::uint64_t spread_bits(std::uint64_t v, int D) {
  std::uint64_t key = 0;
  const int bits = 64 / D;
  for (int b = 0; b < bits; ++b) key |= ((v >> b) & 1u) << (b * D);
  return key;
}
}  // namespace

std::vector<std::int32_t> morton_order(int D, const double* const* positions, std::int64_t n, const double* cell) {
  if (n >= (std::int64_t(1) << 31)) throw Error("particle sort: at most 2^31 - 1 particles");
  const int bits = 64 / D;
  const double top = std::ldexp(1.0, bits) - 1.0;
  double lo[3] = {0, 0, 0};
  for (int k = 0; k < D; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    for (std::int64_t i = 0; i < n; ++i) lo[k] = std::min(lo[k], positions[k][i]);
  }
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(n);
#pragma omp parallel for if (n > kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    std::uint64_t key = 0;
    for (int k = 0; k < D; ++k) {
      const double c = std::min(std::max(std::floor((positions[k][i] - lo[k]) / cell[k]), 0.0), top);
      key |= spread_bits(static_cast<std::uint64_t>(c), D) << k;
    }
    keyed[i] = {key, static_cast<std::int32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());  // (key, index): ties in input order
  std::vector<std::int32_t> order(n);
  for (std::int64_t e = 0; e < n; ++e) order[e] = keyed[e].second;
  return order;
}

bool NeighbourList::needs_rebuild(const double* const* positions, const double* size) const {
  if (builds_ == 0) return true;
  const Index n = n_;
  if ((size != nullptr) != !anchor_size_.empty()) return true;
  // |d_a|^2: the displacement since the build, in units of the scales
  auto shift2 = [&](Index i) {
    double d2 = 0.0;
    for (int k = 0; k < D_; ++k) {
      const double d = positions[k][i] / scale_[k] - anchor_[k * n + i];
      d2 += d * d;
    }
    return d2;
  };
  // With sizes: |d_a| + R |s_a - s_a0|/2 < R skin s_a0/2 for every a bounds what a pair (a, b) can
  // have closed in on its support, |d_a| + |d_b| + R |s_ab - s_ab0|, by R skin s_ab0. A NaN
  // position also triggers a rebuild, which then reports it.
  const double* s0 = size ? anchor_size_.data() : nullptr;
  const double half_R = 0.5 * support_radius_, limit2 = max_shift_ * max_shift_;
  int moved = 0;
#pragma omp parallel for reduction(| : moved) if (n > kParallelMin)
  for (Index i = 0; i < n; ++i) {
    const bool inside = size ? std::sqrt(shift2(i)) + half_R * std::abs(size[i] - s0[i]) < max_shift_ * s0[i]
                             : shift2(i) < limit2;
    if (!inside) moved |= 1;
  }
  return moved != 0;
}

}  // namespace relsph
