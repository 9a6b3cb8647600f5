// Ray queries against the baker's Embree scene, shared by the visibility bake and the
// Monte Carlo ground truth: closest hits with the hit face's normal, and occlusion in
// 16-wide packets.
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <cstdint>
#include <limits>

#include "prt_raytrace/geometry.h"
#include "prt_raytrace/mesh.h"

namespace prt::raytrace {

inline RTCRay make_ray(Vec3 origin, Vec3 direction, float tfar) {
  RTCRay ray;
  ray.org_x = origin.x;
  ray.org_y = origin.y;
  ray.org_z = origin.z;
  ray.dir_x = direction.x;
  ray.dir_y = direction.y;
  ray.dir_z = direction.z;
  ray.tnear = 0.0f;
  ray.tfar = tfar;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}

struct Tracer {
  RTCScene scene;
  const TriangleMesh& mesh;

  struct Hit {
    float t = 0;
    std::uint32_t triangle = 0;
    float u = 0, v = 0;  // Embree's barycentrics: point = (1 - u - v) p0 + u p1 + v p2
    Vec3 face_normal;    // unit, counter-clockwise front
  };

  // Closest hit within tfar; false on a miss.
  bool closest_hit(Vec3 origin, Vec3 direction, float tfar, Hit* out) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit hit;
    hit.ray = make_ray(origin, direction, tfar);
    hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    hit.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &hit);
    if (hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    const std::uint32_t* tri = mesh.indices + 3 * std::size_t(hit.hit.primID);
    const Vec3 p0 = load3(mesh.positions + 3 * std::size_t(tri[0]));
    const Vec3 p1 = load3(mesh.positions + 3 * std::size_t(tri[1]));
    const Vec3 p2 = load3(mesh.positions + 3 * std::size_t(tri[2]));
    out->t = hit.ray.tfar;
    out->triangle = hit.hit.primID;
    out->u = hit.hit.u;
    out->v = hit.hit.v;
    out->face_normal = normalize(cross(p1 - p0, p2 - p0));
    return true;
  }

  // Closest hits of `count` rays (tnear 0, tfar infinity) in 16-wide packets: found[i] = 1 and
  // hits[i] filled where ray i hits something.
  void closest_hit_batch(const Vec3* origins, const Vec3* directions, int count, Hit* hits,
                         std::uint8_t* found) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    for (int first = 0; first < count; first += 16) {
      const int n = std::min(16, count - first);
      alignas(64) RTCRayHit16 packet;
      alignas(64) int valid[16];
      for (int i = 0; i < 16; ++i) {
        const int k = first + std::min(i, n - 1);
        valid[i] = i < n ? -1 : 0;
        packet.ray.org_x[i] = origins[k].x;
        packet.ray.org_y[i] = origins[k].y;
        packet.ray.org_z[i] = origins[k].z;
        packet.ray.dir_x[i] = directions[k].x;
        packet.ray.dir_y[i] = directions[k].y;
        packet.ray.dir_z[i] = directions[k].z;
        packet.ray.tnear[i] = 0.0f;
        packet.ray.tfar[i] = std::numeric_limits<float>::infinity();
        packet.ray.time[i] = 0.0f;
        packet.ray.mask[i] = 0xFFFFFFFFu;
        packet.ray.id[i] = unsigned(i);
        packet.ray.flags[i] = 0;
        packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene, &context, &packet);
      for (int i = 0; i < n; ++i) {
        found[first + i] = packet.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
        if (!found[first + i]) continue;
        Hit& hit = hits[first + i];
        hit.t = packet.ray.tfar[i];
        hit.triangle = packet.hit.primID[i];
        hit.u = packet.hit.u[i];
        hit.v = packet.hit.v[i];
        const std::uint32_t* tri = mesh.indices + 3 * std::size_t(hit.triangle);
        const Vec3 p0 = load3(mesh.positions + 3 * std::size_t(tri[0]));
        const Vec3 p1 = load3(mesh.positions + 3 * std::size_t(tri[1]));
        const Vec3 p2 = load3(mesh.positions + 3 * std::size_t(tri[2]));
        hit.face_normal = normalize(cross(p1 - p0, p2 - p0));
      }
    }
  }

  // Closest hit: returns t (infinity on a miss) and the hit triangle's unit face normal.
  float intersect(Vec3 origin, Vec3 direction, float tfar, Vec3* face_normal) const {
    Hit hit;
    if (!closest_hit(origin, direction, tfar, &hit)) return std::numeric_limits<float>::infinity();
    *face_normal = hit.face_normal;
    return hit.t;
  }

  // Occlusion of `count` rays (shared tnear 0, tfar infinity) in packets of the widest
  // width this Embree build supports natively; blocked[i] = 1 where ray i hits anything.
  void occluded_batch(const Vec3* origins, const Vec3* directions, int count, std::uint8_t* blocked) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    for (int first = 0; first < count; first += 16) {
      const int n = std::min(16, count - first);
      alignas(64) RTCRay16 packet;
      alignas(64) int valid[16];
      for (int i = 0; i < 16; ++i) {
        const int k = first + std::min(i, n - 1);
        valid[i] = i < n ? -1 : 0;
        packet.org_x[i] = origins[k].x;
        packet.org_y[i] = origins[k].y;
        packet.org_z[i] = origins[k].z;
        packet.dir_x[i] = directions[k].x;
        packet.dir_y[i] = directions[k].y;
        packet.dir_z[i] = directions[k].z;
        packet.tnear[i] = 0.0f;
        packet.tfar[i] = std::numeric_limits<float>::infinity();
        packet.time[i] = 0.0f;
        packet.mask[i] = 0xFFFFFFFFu;
        packet.id[i] = unsigned(i);
        packet.flags[i] = 0;
      }
      rtcOccluded16(valid, scene, &context, &packet);
      for (int i = 0; i < n; ++i) blocked[first + i] = packet.tfar[i] < 0.0f;
    }
  }

  bool occluded(Vec3 origin, Vec3 direction) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray = make_ray(origin, direction, std::numeric_limits<float>::infinity());
    rtcOccluded1(scene, &context, &ray);
    return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
  }
};

}  // namespace prt::raytrace
