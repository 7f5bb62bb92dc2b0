#pragma once
// Private: the steps RigRenderer and GltfRenderer take the same way: the options' checks, the back end
// for the options, the projection, the ink pass over the drawn box.
#include <render/gl_context.h>
#include <render/rig_renderer.h>

#include "render_back_end.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <memory>

namespace toonface {

/// \brief \throw std::invalid_argument naming the first option out of range.
void check_render_options(const RenderOptions& options);

/// \brief The back end options.backend names, drawing \p mesh at the options' size.
std::unique_ptr<RenderBackEnd> make_back_end(GlContext& context, const BackEndMesh& mesh,
                                             const RenderOptions& options);

/// \brief GL's perspective projection with y flipped, so that rows read back top-down into a cv::Mat
/// (the winding flips with it).
Eigen::Matrix4f flipped_perspective(double fov_y_deg, double aspect, double near, double far);

/// \brief Draws \p overlay (camera inset, text) over \p image; returns the milliseconds it took.
double draw_overlay(cv::Mat& image, const RenderOverlay& overlay);

/// \brief The ink line: its width in pixels and colour (BGR).
struct InkStyle {
  float radius_px = 2;
  cv::Vec3b bgr{20, 18, 28};
};

/// \brief Our default ink line for \p options: options.outline_px at height 300, scaled to the height.
InkStyle default_ink(const RenderOptions& options);

/// \brief Inks the depth jumps larger than \p threshold (view units) of the back end's last draw into
/// \p image, within the screen box of the model box [lo, hi].
void ink_outline(cv::Mat& image, RenderBackEnd& back_end, const InkStyle& ink,
                 const Eigen::Matrix4f& clip_from_model, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                 float near, float far, float threshold);

}  // namespace toonface
