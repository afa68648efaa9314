#include "registration/correspondences.h"

namespace jr {

PointCorrespondence MakePointCorrespondence(const PointMeasurement& m, int measurement,
                                            const PointLandmark& l, int landmark,
                                            const Intrinsics& camera) {
  PointCorrespondence c;
  c.measurement = measurement;
  c.landmark = landmark;
  c.has_depth = m.has_depth && m.p_in_camera.z() > 0.0;
  c.uv = m.uv;
  c.bearing = camera.Ray(m.uv.x(), m.uv.y()).normalized();
  if (c.has_depth) {
    c.p_in_camera = m.p_in_camera;
    c.sigma_z = m.sigma_z > 0.0 ? m.sigma_z : DepthSigma(m.p_in_camera.z());
  }
  c.p_in_map = l.p_in_map;
  return c;
}

PlaneCorrespondence MakePlaneCorrespondence(const PlaneMeasurement& m, int measurement,
                                            const PlaneLandmark& l, int landmark) {
  PlaneCorrespondence c;
  c.measurement = measurement;
  c.landmark = landmark;
  c.normal_in_camera = m.normal.normalized();
  c.d_in_camera = m.d;
  c.normal_in_map = l.normal;
  c.d_in_map = l.d;
  return c;
}

}  // namespace jr
