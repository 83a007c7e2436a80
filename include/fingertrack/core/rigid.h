// Least-squares rigid fits (Kabsch/Horn) and rigid bodies solved from named markers.
#pragma once
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

struct RigidFit {
  Pose world_T_body;
  double rms = kNaN;  ///< RMS residual of the used markers (m)
  int used = 0;       ///< markers that entered the fit
  bool ok = false;    ///< false with fewer than 3 usable markers or a degenerate layout
};

/// Fits world_T_body minimising sum |world_T_body * p_body[i] - p_world[i]|^2 over the
/// pairs whose world point is finite.
RigidFit fit_rigid(const std::vector<Vec3>& p_body, const std::vector<Vec3>& p_world);

/// A body frame for a marker set: origin at the centroid, x towards the first marker,
/// y normal to the plane of the first three markers, z = x × y.
std::vector<BodyMarker> define_body(const std::vector<std::string>& names, const std::vector<Vec3>& p_world);

/// Adds a rigid body solved per frame from the named markers of the take. The
/// definition comes from the frame where all are visible and that fits the median
/// shape best; the residual per frame goes into mean_error. Throws
/// std::invalid_argument when a marker is missing or no frame shows all of them.
RigidBodyTrack solve_rigid_body(const Take& take, const std::string& body_name,
                                const std::vector<std::string>& marker_names);

/// The take's marker (index) for each of the body's definition markers: "<body>:<marker>"
/// preferred, else "<marker>"; throws std::invalid_argument when one is missing.
std::vector<size_t> body_marker_columns(const Take& take, const RigidBodyTrack& body);

/// For each of the take's markers, whether it is one of a rigid body's own (`body`'s, or any
/// body's when empty): named "<body>:<marker>" or "<marker>" after its definition, any case.
std::vector<bool> rigid_body_markers(const Take& take, const std::string& body = "");

/// Re-solves the poses of a rigid body whose definition is known from the take's
/// markers named "<body>:<marker>" or "<marker>"; frames with fewer than 3 markers are invalid.
void resolve_from_definition(const Take& take, RigidBodyTrack& body);

}  // namespace ft
