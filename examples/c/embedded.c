/*
 * The 2D drop of drop.c through the allocation-free path: the simulation lives in a static
 * buffer sized with meniscus_sim_size and placed with meniscus_sim_init_in. Neither this
 * program nor meniscus calls malloc (stdout gets a static buffer too), so it suits firmware
 * and codes that own their memory.
 *
 * Usage: embedded [steps]    (default 1500)
 * Build: make -C examples/c   (or: cc -std=c99 -Iinclude examples/c/embedded.c
 *        target/release/libmeniscus_ffi.a -lpthread -ldl -lm)
 */
#include "meniscus.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define BOX 10.0
#define RADIUS 2.0
#define SPACING 0.13
#define MAX_PARTICLES 1024

/* The simulation's memory: doubles, so aligned to MENISCUS_SIM_ALIGN (8). */
static double memory[24 * 1024];
static double pos[3 * MAX_PARTICLES];
static uint8_t kinds[MAX_PARTICLES];
static char out_buffer[4096];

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

/* Lattice points of the disc; with out = NULL only counts them. */
static size_t disc(double *out) {
    int i, j, m = (int)(2.0 * RADIUS / SPACING) + 1;
    size_t n = 0;
    for (i = 0; i < m; i++) {
        for (j = 0; j < m; j++) {
            double x = (i - (m - 1) / 2.0) * SPACING, y = (j - (m - 1) / 2.0) * SPACING;
            if (x * x + y * y <= RADIUS * RADIUS) {
                if (out) {
                    out[3 * n] = BOX / 2 + x;
                    out[3 * n + 1] = BOX / 2 + y;
                    out[3 * n + 2] = 0.0;
                }
                n++;
            }
        }
    }
    return n;
}

/* Radius from the second moment about the centroid, as in drop.c. */
static double radius_of(size_t n) {
    double cx = 0.0, cy = 0.0, r2 = 0.0;
    size_t i, inside = 0;
    for (i = 0; i < n; i++) {
        cx += pos[3 * i] / (double)n;
        cy += pos[3 * i + 1] / (double)n;
    }
    for (i = 0; i < n; i++) {
        double dx = pos[3 * i] - cx, dy = pos[3 * i + 1] - cy, d2 = dx * dx + dy * dy;
        if (d2 < 4.0 * RADIUS * RADIUS) {
            r2 += d2;
            inside++;
        }
    }
    return inside ? sqrt(2.0 * r2 / (double)inside) : 0.0;
}

int main(int argc, char **argv) {
    long s, steps = argc > 1 ? atol(argv[1]) : 1500;
    long report = steps >= 15 ? steps / 15 : 1;
    meniscus_params params;
    meniscus_kind water = {1.0, 0.0, 1};
    meniscus_sim *sim = NULL;
    meniscus_diagnostics diag;
    size_t i, bytes, count, n = disc(NULL);
    uint8_t fluid;

    setvbuf(stdout, out_buffer, _IOFBF, sizeof out_buffer);
    if (n > MAX_PARTICLES) {
        return 1;
    }
    CHECK(NULL, meniscus_params_default(&params, sizeof params));
    params.dim = 2;
    params.box_hi[0] = params.box_hi[1] = BOX;
    params.dt = 0.01;
    params.particle_capacity = n;
    CHECK(NULL, meniscus_sim_size(&params, &bytes));
    if (bytes > sizeof memory) {
        fprintf(stderr, "need %lu bytes, have %lu\n", (unsigned long)bytes,
                (unsigned long)sizeof memory);
        return 1;
    }
    CHECK(NULL, meniscus_sim_init_in(memory, sizeof memory, &params, &sim));
    CHECK(sim, meniscus_sim_add_kind(sim, &water, &fluid));
    CHECK(sim, meniscus_sim_set_interaction(sim, fluid, fluid, 0.01));
    disc(pos);
    for (i = 0; i < n; i++) {
        kinds[i] = fluid;
    }
    CHECK(sim, meniscus_sim_add_particles(sim, n, pos, NULL, kinds));
    printf("# meniscus %s: 2D drop in %lu caller bytes, %lu particles, dt = %g\n",
           meniscus_version(), (unsigned long)bytes, (unsigned long)n, params.dt);
    printf("# step time radius mass particles kinetic_energy\n");
    for (s = 0; s <= steps; s += report) {
        if (s > 0) {
            CHECK(sim, meniscus_sim_step(sim, (uint64_t)report));
        }
        CHECK(sim, meniscus_sim_len(sim, &count));
        CHECK(sim, meniscus_sim_positions(sim, pos, sizeof pos / sizeof pos[0]));
        CHECK(sim, meniscus_sim_diagnostics(sim, &diag));
        printf("%ld %.3f %.4f %.1f %lu %.6g\n", s, diag.time, radius_of(count),
               (double)count * water.mass, (unsigned long)count, diag.kinetic_energy);
    }
    CHECK(NULL, meniscus_sim_free(sim));
    fflush(stdout);
    return 0;
}
