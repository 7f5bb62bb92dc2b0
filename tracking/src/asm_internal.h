#pragma once
// Private: the pieces of one ASM search stage shared by the fitter and its training.
#include "asm_features.h"
#include "tracking/asm.h"

namespace toonface::detail {

/// Geometry of a stage's face-aligned frame: model coordinates (unit-norm mean shape) are scaled by
/// `scale` and centred in a crop of `size` pixels.
struct StageFrame {
  float scale = 1.f;
  cv::Size size;
  float cx = 0.f, cy = 0.f;
};

StageFrame stage_frame(const PointDistributionModel& pdm, const AsmStage& stage);

/// \brief The map from image pixels to the stage frame of a shape whose model-to-image pose is \p pose.
Similarity image_to_frame(const StageFrame& frame, const Similarity& pose);

/// \brief Resamples \p image (or its mirror image) by \p image_to_frame into \p work, where the cells
/// (up to \p extent pixels per landmark) of \p points (frame pixels), widened by \p margin, reach.
void build_frame(const cv::Mat& image, bool mirrored, const Similarity& image_to_frame, cv::Size size,
                 const Landmarks& points, float extent, int margin, OrientationIntegral& work);

/// \brief Describes the landmarks of \p shape (in \p image's pixels; with \p mirrored, in the pixels
/// of the horizontally flipped image) for \p stage into \p out. Returns the model-to-image pose.
Similarity stage_descriptors(const PointDistributionModel& pdm, const AsmStage& stage,
                             const StageFrame& frame, const cv::Mat& image, bool mirrored,
                             const Landmarks& shape, OrientationIntegral& work, float* out);

/// \brief Moves \p shape by the tangent-basis step \p step (in the model frame of \p pose) and projects
/// the result back onto the PDM (parameters clamped to +-3 sqrt(lambda)).
Landmarks apply_step(const PointDistributionModel& pdm, const Eigen::MatrixXf& basis, const Similarity& pose,
                     const Landmarks& shape, const Eigen::VectorXf& step);

/// \brief y = diag(\p scale) H x for the rows x cols float16 matrix H (\p halves, row-major bits): each
/// row's sum runs in 8 interleaved lanes, then adds them in a fixed order, so the AVX2 + F16C code and
/// the portable one give the same y. \pre cols % 8 == 0.
void half_matrix_product(const uint16_t* halves, const float* scale, int rows, int cols, const float* x,
                         float* y, SimdLevel level = best_simd_level());

/// \brief Whether half_matrix_product() has its fast (AVX2 + F16C) code on this CPU; without it the
/// search multiplies the float matrices instead (converting float16 in software is slower).
bool fast_half_product();

/// \brief The tangent basis at the PDM mean: 4 similarity directions and the shape modes, orthonormal.
Eigen::MatrixXf tangent_basis(const PointDistributionModel& pdm);

/// \brief The starting shape for a box, given the box prior (scale, dx, dy relative to the side).
Landmarks box_start(const PointDistributionModel& pdm, const cv::Rect2f& box, float scale, float dx, float dy,
                    float rotation = 0.f);

}  // namespace toonface::detail
