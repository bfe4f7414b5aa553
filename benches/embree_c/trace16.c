/*
 * The raw-C baseline of `satrender bench` (row "backend": "embree-c").
 *
 * Traces 16-ray blocks of the shared-corner grid through Embree's C API the plain
 * way an Embree tutorial does it, with nothing of satrender's wrapper in between:
 * one RTCRayHit16 on the stack whose constant fields (time, mask, id, flags) are set
 * once, per block a copy of the eight ray arrays in, `rtcIntersect16` with the
 * COHERENT flag, a copy of the hit arrays out. The rays are the bench's own
 * (satrender::ray::RayBlock, generated outside the timed region for every backend),
 * the hits go to satrender::ray::HitBlock, so the row measures exactly the work the
 * wrapper's `Accel::intersect_blocks` must do, and the ratio between the two rows is
 * the wrapper's overhead.
 *
 * Built by build.rs with the `cc` crate (feature `embree`) against the header build.rs
 * found: SATR_EMBREE_MAJOR is 3 (Debian 12, Embree 3.13) or 4 (Embree 4.x).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#if SATR_EMBREE_MAJOR == 4
#include <embree4/rtcore.h>
#else
#include <embree3/rtcore.h>
#endif

#define LANES 16

/* Layout of satrender::ray::RayBlock (repr(C), align 64). */
typedef struct {
    float org_x[LANES], org_y[LANES], org_z[LANES];
    float dir_x[LANES], dir_y[LANES], dir_z[LANES];
    float tnear[LANES], tfar[LANES];
} satr_ray_block;

/* Layout of satrender::ray::HitBlock (repr(C), align 64). */
typedef struct {
    float t[LANES], u[LANES], v[LANES];
    float ng_x[LANES], ng_y[LANES], ng_z[LANES];
    uint32_t geom_id[LANES], prim_id[LANES], inst_id[LANES];
} satr_hit_block;

/* Size checks the Rust side repeats (src/embree/baseline.rs). */
size_t satrender_embree_c_ray_block_size(void) { return sizeof(satr_ray_block); }
size_t satrender_embree_c_hit_block_size(void) { return sizeof(satr_hit_block); }

/* Closest hits of `n` blocks of `rays` into `hits`. A lane is traced when Embree
 * accepts its ray (the bench's padding lanes have tnear > tfar); others miss. */
void satrender_embree_c_trace16(RTCScene scene, const satr_ray_block *rays,
                                satr_hit_block *hits, size_t n)
{
    RTC_ALIGN(64) int valid[LANES];
    struct RTCRayHit16 rh;
    for (int l = 0; l < LANES; l++) {
        rh.ray.time[l] = 0.0f;
        rh.ray.mask[l] = 0xFFFFFFFFu;
        rh.ray.id[l] = (unsigned)l;
        rh.ray.flags[l] = 0;
    }
#if SATR_EMBREE_MAJOR == 4
    struct RTCIntersectArguments args;
    rtcInitIntersectArguments(&args);
    args.flags = RTC_RAY_QUERY_FLAG_COHERENT;
#else
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
#endif
    for (size_t b = 0; b < n; b++) {
        const satr_ray_block *r = &rays[b];
        for (int l = 0; l < LANES; l++) {
            /* Embree's preconditions (finite origin and direction, 0 <= tnear <= tfar),
             * so that no input reaches undefined behaviour; x - x == 0 iff x is finite.
             * Branch-free, as the wrapper's check. */
            int ok = (r->org_x[l] - r->org_x[l] == 0.0f) & (r->org_y[l] - r->org_y[l] == 0.0f)
                   & (r->org_z[l] - r->org_z[l] == 0.0f) & (r->dir_x[l] - r->dir_x[l] == 0.0f)
                   & (r->dir_y[l] - r->dir_y[l] == 0.0f) & (r->dir_z[l] - r->dir_z[l] == 0.0f)
                   & (r->tnear[l] >= 0.0f) & (r->tnear[l] <= r->tfar[l]);
            valid[l] = -ok;
            /* Lanes Embree does not accept carry an inactive ray (org 0, dir +z,
             * tnear 1 > tfar 0): Debian's Embree 3.13.5 asserts that every lane of a
             * coherent packet is a valid ray, masked or not. */
            rh.ray.org_x[l] = ok ? r->org_x[l] : 0.0f;
            rh.ray.org_y[l] = ok ? r->org_y[l] : 0.0f;
            rh.ray.org_z[l] = ok ? r->org_z[l] : 0.0f;
            rh.ray.dir_x[l] = ok ? r->dir_x[l] : 0.0f;
            rh.ray.dir_y[l] = ok ? r->dir_y[l] : 0.0f;
            rh.ray.dir_z[l] = ok ? r->dir_z[l] : 1.0f;
            rh.ray.tnear[l] = ok ? r->tnear[l] : 1.0f;
            rh.ray.tfar[l] = ok ? r->tfar[l] : 0.0f;
            rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        }
#if SATR_EMBREE_MAJOR == 4
        rtcIntersect16(valid, scene, &rh, &args);
#else
        rtcIntersect16(valid, scene, &ctx, &rh);
#endif
        satr_hit_block *h = &hits[b];
        memcpy(h->t, rh.ray.tfar, sizeof h->t);
        memcpy(h->u, rh.hit.u, sizeof h->u);
        memcpy(h->v, rh.hit.v, sizeof h->v);
        memcpy(h->ng_x, rh.hit.Ng_x, sizeof h->ng_x);
        memcpy(h->ng_y, rh.hit.Ng_y, sizeof h->ng_y);
        memcpy(h->ng_z, rh.hit.Ng_z, sizeof h->ng_z);
        memcpy(h->geom_id, rh.hit.geomID, sizeof h->geom_id);
        memcpy(h->prim_id, rh.hit.primID, sizeof h->prim_id);
        /* The baseline traces flat scenes only, where instance id = geometry id. */
        memcpy(h->inst_id, rh.hit.geomID, sizeof h->inst_id);
    }
}
