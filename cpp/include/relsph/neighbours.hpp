#pragma once
/// Cell-linked-list neighbour search with anisotropic support and a Verlet skin.
///
/// Positions are scaled axis by axis (x/h, y/h, eta/h_eta) so that the kernel support is the
/// unit-free radius R = 2 (a sphere, or in Milne (3+1)D a cylinder: |xi_perp| < R and
/// |xi_eta| < R). The list holds every pair inside the support enlarged by the skin,
/// R_list = R (1 + skin), as CSR (offsets, indices). A full list holds each particle with all
/// its neighbours (each pair twice); a half list (half = true) holds each pair once, in the row
/// of its lower index (j > i): the symmetric pair passes of the simulation add the pair's
/// contribution to both particles.
/// It stays valid until some particle has moved a scaled distance of R skin / 2 since the
/// build: then two particles cannot have closed more than R skin.
#include <cstdint>
#include <vector>

namespace relsph {

enum class SupportShape { Sphere, Cylinder };

/// The order of n particles along a Morton (Z-order) curve through cells of side cell[k] on
/// axis k: order[e] is the index of the particle to put at position e. Particles close in
/// space then sit close in memory, which the pair loops' scattered reads of neighbour b profit
/// from. Ties (one cell) keep the input order, so the result is deterministic.
std::vector<std::int32_t> morton_order(int D, const double* const* positions, std::int64_t n, const double* cell);

class NeighbourList {
 public:
  using Index = std::int64_t;
  /// Neighbour indices are 32-bit: half the memory of the list (particle sets < 2^31).
  using Neighbour = std::int32_t;

  /// positions: D arrays of n coordinates each (structure of arrays); scale[k] = smoothing
  /// length of axis k; shape Cylinder means axes 0..D-2 form the transverse disc and axis D-1
  /// is separate.
  /// size (optional, n values > 0): per-particle factors s_a of the support (sph.adaptive_h); a
  /// pair is then listed within R_list (s_a + s_b)/2 (the pair's symmetrised smoothing length,
  /// Hernquist & Katz 1989), in cells sized for the largest s_a.
  void build(int D, const double* const* positions, Index n, const double* scale, SupportShape shape,
             double support_radius, double skin, bool half = false, const double* size = nullptr);

  /// True when a particle has moved far enough that the list may miss a pair. With sizes: when
  /// some particle's scaled displacement plus R |s_a - s_a(build)|/2 has reached R skin s_a(build)/2
  /// (the sum over a pair then bounds how far it can have closed in on its support).
  bool needs_rebuild(const double* const* positions, const double* size = nullptr) const;

  const std::vector<Index>& offsets() const { return offsets_; }
  const std::vector<Neighbour>& indices() const { return indices_; }
  Index size() const { return n_; }
  bool half() const { return half_; }
  std::int64_t builds() const { return builds_; }
  /// Bytes held: the list (its filled part) and the build scratch.
  std::size_t bytes() const;
  /// Bytes of the CSR list alone (offsets and the filled indices).
  std::size_t list_bytes() const { return offsets_.capacity() * sizeof(Index) + indices_.size() * sizeof(Neighbour); }

 /// The list and what decides its next rebuild, for checkpoints (state_archive.hpp); the
  /// per-thread build buffers are scratch.
  template <class Archive>
  void serialize(Archive& a) {
    a.io(D_), a.io(half_), a.io(n_), a.io(scale_), a.io(max_shift_), a.io(anchor_), a.io(offsets_), a.io(indices_);
    a.io(cell_start_), a.io(cell_fill_), a.io(cell_particles_), a.io(particle_cell_), a.io(builds_);
    a.io(support_radius_), a.io(anchor_size_);
  }

 private:
  int D_ = 0;
  bool half_ = false;
  Index n_ = 0;
  double scale_[3] = {1, 1, 1};
  double max_shift_ = 0.0;       ///< allowed scaled displacement before a rebuild
  std::vector<double> anchor_;   ///< scaled positions at the last build (D * n)
  double support_radius_ = 0.0;  ///< R of the last build
  std::vector<double> anchor_size_;  ///< the sizes s_a at the last build (empty: none given)
  std::vector<double> sorted_size_;  ///< the same, in cell order (scratch of build())
  std::vector<std::vector<Neighbour>> thread_buffers_;  ///< reused between builds
  std::vector<std::vector<Neighbour>> row_buffers_;     ///< per thread: one particle's candidates
  std::vector<double> sorted_;   ///< the same, in cell order (scratch of build())
  std::vector<Index> offsets_;
  std::vector<Neighbour> indices_;
  std::vector<Index> cell_start_, cell_fill_;
  std::vector<std::int32_t> cell_particles_, particle_cell_;  ///< 32-bit: < 2^31 particles and cells
  std::int64_t builds_ = 0;
};

}  // namespace relsph
