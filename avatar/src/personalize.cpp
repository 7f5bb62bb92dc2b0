// Personalization (paper Eq. 11-12): align the head to the cartoon, remesh, blend.
#include <avatar/personalize.h>

#include <Eigen/SVD>

#include <stdexcept>
#include <vector>

namespace toonface {

Personalization personalize(const Mesh& cartoon, const Mesh& head, const RemeshOptions& options) {
  if (cartoon.features.empty()) throw std::invalid_argument("the cartoon has no landmarks");
  if (head.features.empty()) throw std::invalid_argument("the head has no landmarks");
  if (cartoon.features.size() != head.features.size())
    throw std::invalid_argument("the cartoon has " + std::to_string(cartoon.features.size()) +
                                " landmarks, the head " + std::to_string(head.features.size()));
  Points from(head.features.size(), 3), to(cartoon.features.size(), 3);
  for (size_t k = 0; k < head.features.size(); ++k) {
    from.row(k) = head.positions.row(head.features[k]);
    to.row(k) = cartoon.positions.row(cartoon.features[k]);
  }
  Personalization p;
  p.cartoon = cartoon;
  p.head = head;
  p.head.positions = fit_similarity(from, to).apply(head.positions);
  // Remesh with the landmarks on the cartoon's shell (the welded part holding most of them): landmarks
  // on separate parts (e.g. a cartoon's eyeballs carrying the eye points) cannot pull the shell.
  std::vector<int> old_to_new;
  const Mesh welded = weld(cartoon, options.weld_tolerance, &old_to_new);
  const std::vector<int> part = connected_components(welded);
  std::vector<int> votes(welded.vertex_count(), 0);
  int shell = part[old_to_new[cartoon.features[0]]];
  for (int f : cartoon.features)
    if (++votes[part[old_to_new[f]]] > votes[shell]) shell = part[old_to_new[f]];
  std::vector<int> source_features, target_features;
  for (size_t k = 0; k < cartoon.features.size(); ++k)
    if (part[old_to_new[cartoon.features[k]]] == shell) {
      source_features.push_back(cartoon.features[k]);
      target_features.push_back(head.features[k]);
    }
  p.details = compatible_remesh(cartoon, source_features, p.head, target_features, options);
  p.remesh = p.details.result;
  p.remesh.features = cartoon.features;
  return p;
}

Mesh blend_avatar(const Mesh& cartoon, const Mesh& remesh, double a) {
  if (!(a >= 0.0 && a <= 1.0))
    throw std::invalid_argument("blend alpha must be in [0, 1], got " + std::to_string(a));
  if (cartoon.vertex_count() != remesh.vertex_count())
    throw std::invalid_argument("blend: the cartoon has " + std::to_string(cartoon.vertex_count()) +
                                " vertices, the remesh " + std::to_string(remesh.vertex_count()));
  Mesh out = cartoon;
  // (1 - a) c + a r: exactly c at a = 0 and exactly r at a = 1 (0 * x and 1 * x are exact).
  out.positions = (1.0 - a) * cartoon.positions + a * remesh.positions;
  return out;
}

}  // namespace toonface
