#pragma once
// Ground-truth annotation of front-end output (issue 4, item 7): which ground-truth instance each
// point measurement, plane and segment of a frame belongs to, from the frame's instance mask
// (16-bit, 0 = static scene, k = object instance k). Used by front-end tests and by the scoring
// of point classification (eval/evaluate.h), so both agree on "the mask id at a pixel".
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "frontend/types.h"

namespace jr::eval {

// Mask id at the pixel nearest to continuous image coordinates (u, v) (pixel-centre convention:
// pixel (x, y) covers [x - 0.5, x + 0.5)); -1 outside the image.
int MaskIdAt(const cv::Mat& mask16, double u, double v);

// True when some pixel within radius_px (Euclidean) of pixel (x, y) has a different mask id;
// pixels outside the image are ignored. Such points are ambiguous: a keypoint's support straddles
// both sides and the mask itself is exact only to a pixel.
bool NearMaskBoundary(const cv::Mat& mask16, int x, int y, int radius_px);

struct AnnotateOptions {
  int boundary_radius_px = 2;  // px, >= 0: points this close to a mask boundary are flagged
  void Check() const;
};

struct RegionAnnotation {
  int gt_id = -1;       // majority mask id over the region's pixels (-1: region has no pixel)
  double purity = 0.0;  // fraction of the region's pixels with that id, in [0, 1]
  int pixel_count = 0;  // pixels counted
};

struct FrameAnnotation {
  std::vector<int> point_gt_id;              // per point: mask id at its pixel (-1 outside)
  std::vector<uint8_t> point_near_boundary;  // per point: 1 when within the boundary radius
  std::vector<RegionAnnotation> planes;      // per plane measurement
  std::vector<RegionAnnotation> segments;    // per segment
};

// Planes and segments are annotated from FrameFeatures::plane_labels / segment_labels (CV_32S)
// when present; otherwise from their member points (a plane through its segment's points).
// Throws jr::Error when the mask is not CV_16UC1 or a label image has another size.
FrameAnnotation AnnotateFrame(const FrameFeatures& features, const cv::Mat& mask16,
                              const AnnotateOptions& options = {});

// Majority mask id and purity of each label 0..count-1 of a CV_32S label image (-1 = none), e.g.
// depth-segment labels before they become segments. Throws jr::Error on a type or size mismatch.
std::vector<RegionAnnotation> AnnotateLabels(const cv::Mat& labels, int count,
                                             const cv::Mat& mask16);

// Fraction of instance `id`'s pixels in the mask that lie in a region whose majority id is `id`
// and whose purity is >= min_purity (regions: label image + their annotation, as above); 0 when
// the instance has no pixel. This is the "moving object covered by pure segments" criterion.
double PureCoverage(const cv::Mat& labels, const std::vector<RegionAnnotation>& regions,
                    const cv::Mat& mask16, int id, double min_purity);

}  // namespace jr::eval
