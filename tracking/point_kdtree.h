#pragma once
// A nanoflann KD-tree over a std::vector of fixed-size points (3D positions or feature vectors). nanoflann 1.4
// indexes with uint32_t and measures squared L2 distances.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nanoflann.hpp>
#include <vector>

namespace twinlabel {

template <typename Point, typename Scalar, int Dim>
struct PointVectorAdaptor {
  const std::vector<Point>& pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  Scalar kdtree_get_pt(size_t i, size_t dim) const { return pts[i][static_cast<int>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const { return false; }
};

// The tree keeps a reference to the points: they must outlive it and stay unchanged.
template <typename Point, typename Scalar, int Dim>
class PointKdTree {
 public:
  explicit PointKdTree(const std::vector<Point>& points)
      : adaptor_{points}, tree_(Dim, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree_.buildIndex();
  }
  // Nearest point to query (Dim values); returns false for an empty tree.
  bool Nearest(const Scalar* query, uint32_t* index, Scalar* distance2) const {
    if (adaptor_.pts.empty()) return false;
    return tree_.knnSearch(query, 1, index, distance2) == 1;
  }
  // Points within sqrt(radius2) of query, as (index, squared distance), unsorted.
  void Radius(const Scalar* query, Scalar radius2, std::vector<std::pair<uint32_t, Scalar>>* out) const {
    tree_.radiusSearch(query, radius2, *out, nanoflann::SearchParams(32, 0.f, false));
  }
  // How many points lie within sqrt(radius2) of query, counting no further than max_count (the search stops there).
  size_t CountWithin(const Scalar* query, Scalar radius2, size_t max_count) const {
    CountingResultSet counter{radius2, max_count};
    tree_.findNeighbors(counter, query, nanoflann::SearchParams(32, 0.f, false));
    return counter.count;
  }

 private:
  // A nanoflann result set that only counts, and ends the search once max_count points are found.
  struct CountingResultSet {
    Scalar radius2;
    size_t max_count;
    size_t count = 0;
    void init() {}
    void clear() { count = 0; }
    size_t size() const { return count; }
    bool full() const { return true; }
    bool addPoint(Scalar dist, uint32_t) {
      if (dist < radius2) ++count;
      return count < max_count;
    }
    Scalar worstDist() const { return radius2; }
  };
  using Adaptor = PointVectorAdaptor<Point, Scalar, Dim>;
  Adaptor adaptor_;
  nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<Scalar, Adaptor>, Adaptor, Dim, uint32_t> tree_;
};

using Point3Tree = PointKdTree<Eigen::Vector3d, double, 3>;

}  // namespace twinlabel
