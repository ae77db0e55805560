/*
 * A 2D drop relaxes: a disc of particles on a square lattice, in a periodic box with no
 * gravity and the paper's drop-oscillation parameters (MODEL.md: kT = 0.067, co-volume
 * 0.014, attraction 0.0052, viscosity 0, s = 0.01), settles into a round drop.
 * About fifteen times in the run it prints the drop's radius (from the second moment of
 * the particles near its centre: R = sqrt(2 <|r - c|^2>) for a uniform disc) and its mass.
 *
 * Usage: drop [steps]    (default 1500)
 * Build: make -C examples/c   (or: cc -std=c99 -Iinclude examples/c/drop.c
 *        target/release/libmeniscus_ffi.a -lpthread -ldl -lm)
 */
#include "meniscus.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define BOX 10.0     /* periodic box side (units of the kernel support 3h) */
#define RADIUS 2.0   /* initial disc radius */
#define SPACING 0.13 /* lattice spacing: near the liquid's zero-pressure density */

/* Print the last error and stop if a call failed. */
#define CHECK(sim, call)                                                               \
    do {                                                                               \
        meniscus_status status_ = (call);                                              \
        if (status_ != MENISCUS_STATUS_OK) {                                           \
            char msg_[MENISCUS_MESSAGE_CAPACITY + 1];                                  \
            meniscus_last_error((sim), msg_, sizeof msg_, NULL);                       \
            fprintf(stderr, "%s failed: %s (%s)\n", #call,                             \
                    meniscus_status_str(status_), msg_);                               \
            exit(1);                                                                   \
        }                                                                              \
    } while (0)

/* Radius and mass of the drop: centroid of all particles, then the second moment of those
   within twice the initial radius of it (vapour particles further out are left out). */
static void measure(const double *pos, const uint8_t *kinds, size_t n, double mass_of_kind,
                    double *radius, double *mass) {
    double cx = 0.0, cy = 0.0, r2 = 0.0;
    size_t i, inside = 0;
    for (i = 0; i < n; i++) {
        cx += pos[3 * i];
        cy += pos[3 * i + 1];
    }
    cx /= (double)n;
    cy /= (double)n;
    for (i = 0; i < n; i++) {
        double dx = pos[3 * i] - cx, dy = pos[3 * i + 1] - cy, d2 = dx * dx + dy * dy;
        if (d2 < 4.0 * RADIUS * RADIUS) {
            r2 += d2;
            inside++;
        }
    }
    *radius = inside ? sqrt(2.0 * r2 / (double)inside) : 0.0;
    *mass = 0.0;
    for (i = 0; i < n; i++) {
        *mass += kinds[i] == 0 ? mass_of_kind : 0.0;
    }
}

int main(int argc, char **argv) {
    long steps = argc > 1 ? atol(argv[1]) : 1500;
    long report = steps >= 15 ? steps / 15 : 1;
    meniscus_params params;
    meniscus_kind water = {1.0, 0.0, 1};
    meniscus_sim *sim = NULL;
    meniscus_diagnostics diag;
    double *pos, radius, mass;
    uint8_t *kinds, fluid;
    size_t n = 0, count, cap;
    int i, j, m = (int)(2.0 * RADIUS / SPACING) + 1;
    long s;

    if (meniscus_version_number() != MENISCUS_VERSION_NUMBER) {
        fprintf(stderr, "header %s but library %s\n", MENISCUS_VERSION, meniscus_version());
        return 1;
    }
    CHECK(NULL, meniscus_params_default(&params, sizeof params));
    params.dim = 2;
    params.box_hi[0] = params.box_hi[1] = BOX;
    params.dt = 0.01;
    cap = (size_t)(m * m);
    params.particle_capacity = cap;
    CHECK(NULL, meniscus_sim_new(&params, &sim));
    CHECK(sim, meniscus_sim_add_kind(sim, &water, &fluid));
    CHECK(sim, meniscus_sim_set_interaction(sim, fluid, fluid, 0.01));

    pos = (double *)malloc(3 * cap * sizeof *pos);
    kinds = (uint8_t *)malloc(cap);
    if (!pos || !kinds) {
        return 1;
    }
    for (i = 0; i < m; i++) {
        for (j = 0; j < m; j++) {
            double x = (i - (m - 1) / 2.0) * SPACING, y = (j - (m - 1) / 2.0) * SPACING;
            if (x * x + y * y <= RADIUS * RADIUS) {
                pos[3 * n] = BOX / 2 + x;
                pos[3 * n + 1] = BOX / 2 + y;
                pos[3 * n + 2] = 0.0;
                kinds[n] = fluid;
                n++;
            }
        }
    }
    CHECK(sim, meniscus_sim_add_particles(sim, n, pos, NULL, kinds));
    printf("# meniscus %s: 2D drop, %lu particles, dt = %g\n", meniscus_version(),
           (unsigned long)n, params.dt);
    printf("# step time radius mass particles kinetic_energy\n");
    for (s = 0; s <= steps; s += report) {
        if (s > 0) {
            CHECK(sim, meniscus_sim_step(sim, (uint64_t)report));
        }
        CHECK(sim, meniscus_sim_len(sim, &count));
        CHECK(sim, meniscus_sim_positions(sim, pos, 3 * cap));
        CHECK(sim, meniscus_sim_kinds(sim, kinds, cap));
        CHECK(sim, meniscus_sim_diagnostics(sim, &diag));
        measure(pos, kinds, count, water.mass, &radius, &mass);
        printf("%ld %.3f %.4f %.1f %lu %.6g\n", s, diag.time, radius, mass,
               (unsigned long)count, diag.kinetic_energy);
    }
    free(pos);
    free(kinds);
    CHECK(NULL, meniscus_sim_free(sim));
    return 0;
}
