#pragma once
/// \file personalize.h
/// \brief A cartoon that looks like a person (paper Eq. 11-12): the cartoon remeshed onto the person's
/// reconstructed head, I_remesh = CR(I_cartoon, H), then blended I = a I_remesh + (1 - a) I_cartoon.

#include <avatar/mesh.h>
#include <avatar/remesh.h>
#include <avatar/similarity.h>

namespace toonface {

/// \brief The personalized cartoon before blending.
struct Personalization {
  Mesh cartoon;  ///< the cartoon as given (its UVs, parts and features)
  Mesh head;     ///< the person's head moved into the cartoon's frame (similarity on the landmarks)
  Mesh remesh;   ///< CR(cartoon, head): the cartoon's connectivity, UVs and features, the head's shape
  RemeshResult details;
};

/// \brief Remeshes \p cartoon onto \p head after aligning the head to the cartoon by the similarity
/// that best maps their landmarks (so blending mixes shapes, not positions or sizes). Only the landmarks on
/// the cartoon's shell (the welded part holding most of them) drive the remesh; landmarks on separate
/// parts (eyeballs) follow it.
/// \pre cartoon.features and head.features list the same landmarks (e.g. the 68 iBUG points).
/// \throw std::invalid_argument if either has no features or their counts differ (naming them);
/// what compatible_remesh throws otherwise.
Personalization personalize(const Mesh& cartoon, const Mesh& head, const RemeshOptions& options = {});

/// \brief I = a * remesh + (1 - a) * cartoon per vertex; triangles, UVs and features are the cartoon's.
/// a = 0 gives the cartoon and a = 1 the remesh exactly.
/// \throw std::invalid_argument if a is outside [0, 1] or the vertex counts differ.
Mesh blend_avatar(const Mesh& cartoon, const Mesh& remesh, double a);

}  // namespace toonface
