/*
 * A fracture's reflecting surfaces set from C (meniscus_sim_set_surfaces): particles thrown
 * down and up at a wavy lower and a flat upper surface stay inside the aperture at every
 * step and bounce; bad grids and heights get the documented statuses; the boundary
 * pressure floor is set and cleared. Prints "surfaces ok" when all checks pass. Run by
 * ffi/tests/c_api.rs.
 */
#include "meniscus.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>

#define N 16
#define L 4.0
#define COUNT 200

static int failures = 0;

#define EXPECT(cond)                                                                   \
    do {                                                                               \
        if (!(cond)) {                                                                 \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);   \
            failures++;                                                                \
        }                                                                              \
    } while (0)

static double lower_at(double x) { return 0.8 + 0.2 * sin(2.0 * 3.14159265358979 * x / L); }

int main(void) {
    meniscus_params p;
    meniscus_sim *sim = NULL;
    meniscus_kind fluid = {1.0, 1.0, 1};
    meniscus_surface_grid g = {N, N, 0.0, 0.0, L / N, L / N, 0};
    static double lower[N * N], upper[N * N], pos[3 * COUNT], vel[3 * COUNT];
    uint8_t kinds[COUNT], k;
    uint64_t bounces = 0, b;
    size_t i, n;
    int s;

    meniscus_params_default(&p, sizeof p);
    p.dim = 3;
    p.box_hi[0] = p.box_hi[1] = L;
    p.box_hi[2] = 3.0;
    p.periodic[2] = 0;
    p.dt = 0.01;
    p.gravity[2] = -0.5;
    p.particle_capacity = COUNT;
    EXPECT(meniscus_sim_new(&p, &sim) == MENISCUS_STATUS_OK);
    EXPECT(meniscus_sim_add_kind(sim, &fluid, &k) == MENISCUS_STATUS_OK);
    EXPECT(meniscus_sim_set_interaction(sim, k, k, 0.001) == MENISCUS_STATUS_OK);
    for (i = 0; i < N * N; i++) {
        lower[i] = lower_at((double)(i % N) * L / N);
        upper[i] = 2.2;
    }
    for (i = 0; i < COUNT; i++) {
        double x = fmod(0.37 * (double)i, L), y = fmod(0.61 * (double)i, L);
        pos[3 * i] = x;
        pos[3 * i + 1] = y;
        pos[3 * i + 2] = lower_at(x) + 0.05 + fmod(0.013 * (double)i, 1.0);
        vel[3 * i] = 0.1;
        vel[3 * i + 1] = 0.0;
        vel[3 * i + 2] = (i % 2) ? -1.0 : 1.0;
        kinds[i] = k;
    }
    EXPECT(meniscus_sim_add_particles(sim, COUNT, pos, vel, kinds) == MENISCUS_STATUS_OK);

    /* Refused: NULL heights, a grid of 2 points, crossing heights, a huge grid. */
    EXPECT(meniscus_sim_set_surfaces(sim, &g, NULL, upper) == MENISCUS_STATUS_NULL_PARAMETER);
    g.nx = 2;
    EXPECT(meniscus_sim_set_surfaces(sim, &g, lower, upper) == MENISCUS_STATUS_INVALID_PARAMETER);
    g.nx = N;
    EXPECT(meniscus_sim_set_surfaces(sim, &g, upper, lower) == MENISCUS_STATUS_INVALID_PARAMETER);
    g.nx = (size_t)1 << 40;
    EXPECT(meniscus_sim_set_surfaces(sim, &g, lower, upper) == MENISCUS_STATUS_INVALID_PARAMETER);
    g.nx = N;
    EXPECT(meniscus_sim_set_surfaces(sim, &g, lower, upper) == MENISCUS_STATUS_OK);

    for (s = 0; s < 200; s++) {
        EXPECT(meniscus_sim_step(sim, 1) == MENISCUS_STATUS_OK);
        EXPECT(meniscus_sim_surface_bounces(sim, &b) == MENISCUS_STATUS_OK);
        bounces += b;
        EXPECT(meniscus_sim_len(sim, &n) == MENISCUS_STATUS_OK);
        EXPECT(meniscus_sim_positions(sim, pos, 3 * COUNT) == MENISCUS_STATUS_OK);
        for (i = 0; i < n; i++) {
            /* The flat upper surface exactly; the wavy lower one to the interpolation. */
            EXPECT(pos[3 * i + 2] <= 2.2);
            EXPECT(pos[3 * i + 2] >= lower_at(pos[3 * i]) - 1e-3);
        }
    }
    EXPECT(bounces > 20);
    EXPECT(meniscus_sim_surface_bounces(sim, NULL) == MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT(meniscus_sim_set_boundary_pressure_floor(sim, 0.0, 1) == MENISCUS_STATUS_OK);
    EXPECT(meniscus_sim_set_boundary_pressure_floor(sim, NAN, 1) == MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT(meniscus_sim_set_boundary_pressure_floor(sim, 0.0, 0) == MENISCUS_STATUS_OK);
    EXPECT(meniscus_sim_clear_surfaces(sim) == MENISCUS_STATUS_OK);
    EXPECT(meniscus_sim_free(sim) == MENISCUS_STATUS_OK);
    if (failures) {
        fprintf(stderr, "%d checks failed\n", failures);
        return 1;
    }
    printf("surfaces ok (%lu bounces)\n", (unsigned long)bounces);
    return 0;
}
