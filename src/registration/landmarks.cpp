#include "registration/landmarks.h"

#include <cmath>
#include <unordered_set>

#include "core/error.h"

namespace jr {

void LandmarkSet::Check() const {
  JR_CHECK(
      descriptors.empty() ? points.empty() : descriptors.rows == static_cast<int>(points.size()),
      "LandmarkSet.descriptors has ", descriptors.rows, " rows for ", points.size(),
      " point landmarks");
  JR_CHECK(descriptors.empty() || descriptors.type() == CV_32F,
           "LandmarkSet.descriptors must be CV_32F, got type ", descriptors.type());
  std::unordered_set<LandmarkId> point_ids, plane_ids;
  for (size_t i = 0; i < points.size(); ++i) {
    JR_CHECK(point_ids.insert(points[i].id).second, "LandmarkSet.points[", i, "]: duplicate id ",
             points[i].id);
    JR_CHECK(points[i].p_in_map.allFinite(), "LandmarkSet.points[", i, "]: non-finite position");
  }
  for (size_t i = 0; i < planes.size(); ++i) {
    JR_CHECK(plane_ids.insert(planes[i].id).second, "LandmarkSet.planes[", i, "]: duplicate id ",
             planes[i].id);
    JR_CHECK(std::abs(planes[i].normal.norm() - 1.0) < 1e-6 && std::isfinite(planes[i].d),
             "LandmarkSet.planes[", i, "]: normal must be unit and d finite");
  }
  for (size_t s = 0; s < segments.size(); ++s) {
    for (LandmarkId id : segments[s].point_ids)
      JR_CHECK(point_ids.count(id), "LandmarkSet.segments[", s, "].point_ids: unknown id ", id);
    for (LandmarkId id : segments[s].plane_ids)
      JR_CHECK(plane_ids.count(id), "LandmarkSet.segments[", s, "].plane_ids: unknown id ", id);
  }
}

}  // namespace jr
