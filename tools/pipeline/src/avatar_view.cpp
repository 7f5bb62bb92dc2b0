// The render stage (see avatar_view.h).
#include "pipeline/avatar_view.h"

#include <avatar/vrm_expressions.h>

namespace toonface {

namespace {

RenderOptions render_options(const ViewOptions& options) {
  RenderOptions r;
  r.width = options.size.width;
  r.height = options.size.height;
  if (options.background) r.background = *options.background;
  return r;
}

// The CPU back end makes no GL call: no EGL context to create (nor to need).
std::unique_ptr<GlContext> own_context() {
  if (default_render_backend() == RenderBackend::cpu) return std::make_unique<NoGlContext>();
  return std::make_unique<HeadlessGlContext>();
}

}  // namespace

AvatarView::AvatarView(const Avatar& avatar, const ViewOptions& options)
    : own_context_(own_context()), context_(*own_context_), options_(options), model_(avatar) {
  make_renderer();
}

AvatarView::AvatarView(GlContext& context, const Avatar& avatar, const ViewOptions& options)
    : context_(context), options_(options), model_(avatar) {
  make_renderer();
}

AvatarView::~AvatarView() = default;

void AvatarView::make_renderer() {
  overlay_.text = options_.text;
  if (model_.gltf) {
    // Only expressions with texture transform binds need evaluating here: their morph binds are already
    // in the weights (drive_weights()).
    for (const VrmExpression& e : model_.gltf->expressions)
      uv_binds_ = uv_binds_ || !e.texture_transforms.empty();
    GltfRenderOptions g;
    g.render = render_options(options_);
    g.framing = options_.framing;
    g.toon = options_.toon;
    gltf_ = std::make_unique<GltfRenderer>(context_, *model_.gltf, g);
  } else {
    rig_ = std::make_unique<RigRenderer>(context_, model_.rig, render_options(options_));
  }
}

const cv::Mat& AvatarView::render(const Eigen::VectorXd& weights, const ArkitWeights& arkit,
                                  const RenderPose& pose, const cv::Mat& camera,
                                  const std::vector<cv::Point2f>& landmarks) {
  if (gltf_) {
    const GltfScene& scene = *model_.gltf;
    // VRM texture transform binds (e.g. an eye texture's offset per expression) follow the expressions.
    VrmExpressionEffect effect;
    const bool binds = uv_binds_;
    if (binds)
      effect = evaluate_vrm_expressions(scene, vrm_expression_weights(scene, model_.gltf_map, arkit));
    avatar_ = gltf_->render(mesh_weights(scene, weights), pose, binds ? &effect : nullptr, overlay_);
  } else {
    avatar_ = rig_->render(weights, pose, overlay_);
  }
  frame_ = options_.side_by_side && !camera.empty()
               ? side_by_side(camera, landmarks_shown_ ? landmarks : std::vector<cv::Point2f>{}, avatar_)
               : avatar_;
  return frame_;
}

const RenderTimings& AvatarView::last_timings() const {
  return gltf_ ? gltf_->last_timings() : rig_->last_timings();
}

std::vector<std::string> AvatarView::warnings() const {
  return gltf_ ? gltf_->warnings() : std::vector<std::string>{};
}

cv::Size AvatarView::frame_size(cv::Size camera) const {
  return options_.side_by_side ? side_by_side_size(camera, options_.size) : options_.size;
}

}  // namespace toonface
