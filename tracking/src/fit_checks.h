#pragma once
// Private: geometric sanity tests on a fitted shape, shared by the backends.
#include "tracking/landmarks.h"

namespace toonface {

/// \brief True if \p shape looks like a face: finite, eyes level-ish and apart, nose and mouth below
/// the eyes in the face's own frame, jaw wider than the mouth. Catches collapsed or flipped fits.
bool plausible_face_shape(const Landmarks& shape);

}  // namespace toonface
