/*
 * Every documented failure status, checked from C: NULL pointers, too-small buffers,
 * misaligned memory, wrong capacities, invalid settings, unknown kinds, invalid scenario
 * text, unsupported functions, freed handles; and a scenario checkpoint round trip.
 * Usage: errors [dir for a checkpoint file]. Exits 0 when all checks pass; prints each
 * failed check. Run by ffi/tests/c_api.rs.
 */
#include "meniscus.h"
#include "meniscus.h" /* twice: the include guard holds */

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static int failures = 0;

#define EXPECT(cond)                                                                   \
    do {                                                                               \
        if (!(cond)) {                                                                 \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);   \
            failures++;                                                                \
        }                                                                              \
    } while (0)

#define EXPECT_STATUS(call, want)                                                      \
    do {                                                                               \
        meniscus_status got_ = (call);                                                 \
        if (got_ != (want)) {                                                          \
            char msg_[MENISCUS_MESSAGE_CAPACITY + 1];                                  \
            meniscus_last_error(NULL, msg_, sizeof msg_, NULL);                        \
            fprintf(stderr, "%s:%d: %s returned %u (%s), wanted %s; last error: %s\n",  \
                    __FILE__, __LINE__, #call, (unsigned)got_, meniscus_status_str(got_), \
                    #want, msg_);                                                      \
            failures++;                                                                \
        }                                                                              \
    } while (0)

static double memory[8192];

static meniscus_params small_2d(void) {
    meniscus_params p;
    meniscus_params_default(&p, sizeof p);
    p.dim = 2;
    p.box_hi[0] = p.box_hi[1] = 3.0;
    p.particle_capacity = 4;
    return p;
}

static void versions(void) {
    EXPECT(strcmp(meniscus_version(), MENISCUS_VERSION) == 0);
    EXPECT(meniscus_version_number() == MENISCUS_VERSION_NUMBER);
    EXPECT(strcmp(meniscus_status_str(MENISCUS_STATUS_OK), "ok") == 0);
    EXPECT(strcmp(meniscus_status_str(9999), "unknown status") == 0);
    EXPECT(MENISCUS_STATUS_PANIC != MENISCUS_STATUS_NULL_PARAMETER);
}

static void null_pointers(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim = (meniscus_sim *)&p; /* must be overwritten with NULL on failure */
    size_t n;
    char msg[MENISCUS_MESSAGE_CAPACITY + 1];
    meniscus_kind k = {1.0, 0.0, 1};

    EXPECT_STATUS(meniscus_params_default(NULL, sizeof(meniscus_params)), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_new(NULL, &sim), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT(sim == NULL);
    EXPECT_STATUS(meniscus_sim_new(&p, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_size(&p, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_size(NULL, &n), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_cells_needed(NULL, &n), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_init_in(NULL, 100, &p, &sim), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_len(NULL, &n), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_step(NULL, 1), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_kind(NULL, &k, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_free(NULL), MENISCUS_STATUS_OK);
    /* The thread's last error names the argument. */
    EXPECT_STATUS(meniscus_sim_new(&p, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "out") != NULL && n == strlen(msg));

    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, NULL, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_len(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 1, NULL, NULL, NULL),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 0, NULL, NULL, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_diagnostics(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_gravity(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    /* The handle's own last error. */
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, NULL), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "gravity") != NULL);
    /* With no particles the output buffers may be NULL. */
    EXPECT_STATUS(meniscus_sim_positions(sim, NULL, 0), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_last_error(sim, NULL, 10, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

static void too_small_buffers(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim;
    double pos[6] = {1.0, 1.0, 0.0, 1.5, 1.2, 0.0}, vel[6] = {0.1, 0, 0, 0, -0.2, 0};
    double out[6] = {0}, small[5];
    uint8_t kinds[2] = {0, 0}, kout[1];
    char msg[MENISCUS_MESSAGE_CAPACITY + 1], tiny[8];
    meniscus_kind k = {1.0, 0.0, 1};
    size_t bytes, len;

    EXPECT_STATUS(meniscus_sim_size(&p, &bytes), MENISCUS_STATUS_OK);
    EXPECT(bytes > 0 && bytes <= sizeof memory && bytes % MENISCUS_SIM_ALIGN == 0);
    sim = (meniscus_sim *)&p;
    EXPECT_STATUS(meniscus_sim_init_in(memory, bytes - 1, &p, &sim),
                  MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT(sim == NULL);
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, NULL), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "need") != NULL);
    EXPECT_STATUS(meniscus_sim_init_in((char *)memory + 4, bytes, &p, &sim),
                  MENISCUS_STATUS_MISALIGNED);
    EXPECT_STATUS(meniscus_sim_init_in(memory, bytes, &p, &sim), MENISCUS_STATUS_OK);
    EXPECT((void *)sim == (void *)memory);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 2, pos, vel, kinds), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_positions(sim, small, 5), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT_STATUS(meniscus_sim_velocities(sim, small, 5), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT_STATUS(meniscus_sim_densities(sim, small, 1), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT_STATUS(meniscus_sim_pressures(sim, small, 1), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT_STATUS(meniscus_sim_kinds(sim, kout, 1), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT_STATUS(meniscus_sim_positions(sim, out, 6), MENISCUS_STATUS_OK);
    EXPECT(memcmp(out, pos, sizeof pos) == 0);
    EXPECT_STATUS(meniscus_sim_velocities(sim, out, 6), MENISCUS_STATUS_OK);
    EXPECT(memcmp(out, vel, sizeof vel) == 0);
    /* A message cut to fit is still terminated, and its full length is reported. */
    EXPECT_STATUS(meniscus_sim_kinds(sim, kout, 1), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT_STATUS(meniscus_last_error(sim, tiny, sizeof tiny, &len),
                  MENISCUS_STATUS_BUFFER_TOO_SMALL);
    EXPECT(strlen(tiny) == sizeof tiny - 1 && len > sizeof tiny);
    EXPECT_STATUS(meniscus_last_error(sim, NULL, 0, &len), MENISCUS_STATUS_BUFFER_TOO_SMALL);
    /* Free in caller memory, then the handle is dead. */
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_step(sim, 1), MENISCUS_STATUS_INVALID_HANDLE);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_INVALID_HANDLE);
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, NULL),
                  MENISCUS_STATUS_INVALID_HANDLE);
}

static void capacities_and_settings(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim = NULL;
    double pos[15] = {0}, pos3[3] = {1.0, 1.0, 0.5}, m[4] = {0.01, 0.02, 0.03, 0.01};
    double g[3] = {0.0, 0.0, 1.0};
    uint8_t kinds[5] = {0, 0, 0, 0, 0}, bad_kind = 3, id;
    meniscus_kind k = {1.0, 0.0, 1}, bad = {-1.0, 0.0, 1};
    size_t n, cells;
    int i;

    /* Wrong capacities. */
    EXPECT_STATUS(meniscus_cells_needed(&p, &cells), MENISCUS_STATUS_OK);
    EXPECT(cells >= 9); /* at least one cell per support on each axis */
    p.cell_capacity = cells - 1;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_CAPACITY_TOO_SMALL);
    EXPECT_STATUS(meniscus_sim_size(&p, &n), MENISCUS_STATUS_CAPACITY_TOO_SMALL);
    p.cell_capacity = cells + 5; /* more than needed is fine */
    EXPECT_STATUS(meniscus_sim_size(&p, &n), MENISCUS_STATUS_OK);
    p = small_2d();
    if (sizeof(size_t) > 4) {
        p.particle_capacity = (size_t)UINT32_MAX + 1;
        EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    }
    p = small_2d();
    p.particle_capacity = SIZE_MAX / 2;
    EXPECT_STATUS(meniscus_sim_size(&p, &n), MENISCUS_STATUS_INVALID_PARAMETER);

    /* Invalid settings. */
    p = small_2d();
    p.dim = 4;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p = small_2d();
    p.h = -1.0;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p = small_2d();
    p.dt = nan("");
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p = small_2d();
    p.box_hi[0] = 2.0; /* a periodic axis shorter than three supports */
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p = small_2d();
    p.eos_limit_fraction = 1.5;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT(sim == NULL);

    /* Particles beyond capacity: all or nothing. */
    p = small_2d();
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 1, pos, NULL, kinds),
                  MENISCUS_STATUS_UNKNOWN_KIND);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &bad, &id), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, &id), MENISCUS_STATUS_OK);
    EXPECT(id == 0);
    for (i = 0; i < 5; i++) {
        pos[3 * i] = 0.5 + 0.4 * i;
        pos[3 * i + 1] = 1.0;
    }
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 5, pos, NULL, kinds), MENISCUS_STATUS_FULL);
    EXPECT_STATUS(meniscus_sim_len(sim, &n), MENISCUS_STATUS_OK);
    EXPECT(n == 0);
    kinds[2] = bad_kind;
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 3, pos, NULL, kinds),
                  MENISCUS_STATUS_UNKNOWN_KIND);
    EXPECT_STATUS(meniscus_sim_len(sim, &n), MENISCUS_STATUS_OK);
    EXPECT(n == 0); /* the first two were rolled back */
    kinds[2] = 0;
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 1, pos3, NULL, kinds),
                  MENISCUS_STATUS_INVALID_PARAMETER); /* z != 0 in 2D */
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 4, pos, NULL, kinds), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 1, pos, NULL, kinds), MENISCUS_STATUS_FULL);

    /* Removal: one flag per particle, order kept. */
    {
        uint8_t keep[4] = {1, 0, 1, 0};
        double left[6];
        size_t removed = 0;
        EXPECT_STATUS(meniscus_sim_remove_particles(sim, keep, 3, &removed),
                      MENISCUS_STATUS_INVALID_PARAMETER);
        EXPECT_STATUS(meniscus_sim_remove_particles(sim, NULL, 4, &removed),
                      MENISCUS_STATUS_NULL_PARAMETER);
        EXPECT_STATUS(meniscus_sim_remove_particles(sim, keep, 4, &removed), MENISCUS_STATUS_OK);
        EXPECT(removed == 2);
        EXPECT_STATUS(meniscus_sim_positions(sim, left, 6), MENISCUS_STATUS_OK);
        EXPECT(left[0] == pos[0] && left[3] == pos[6]);
        EXPECT_STATUS(meniscus_sim_add_particles(sim, 2, pos + 3, NULL, kinds),
                      MENISCUS_STATUS_OK);
        EXPECT_STATUS(meniscus_sim_refresh(sim), MENISCUS_STATUS_OK);
        EXPECT_STATUS(meniscus_sim_refresh(NULL), MENISCUS_STATUS_NULL_PARAMETER);
    }

    /* Kinds and interactions. */
    EXPECT_STATUS(meniscus_sim_set_interaction(sim, 0, 5, 0.01), MENISCUS_STATUS_UNKNOWN_KIND);
    EXPECT_STATUS(meniscus_sim_set_interaction(sim, 0, 0, INFINITY),
                  MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, &id), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_set_interactions(sim, m, 2), MENISCUS_STATUS_INVALID_PARAMETER);
    m[2] = 0.02;
    EXPECT_STATUS(meniscus_sim_set_interactions(sim, m, 3), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_interactions(sim, m, 2), MENISCUS_STATUS_OK);
    for (i = 2; i < MENISCUS_MAX_KINDS; i++) {
        EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, &id), MENISCUS_STATUS_OK);
    }
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, &id), MENISCUS_STATUS_FULL);
    EXPECT_STATUS(meniscus_sim_set_gravity(sim, g), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_dt(sim, 0.0), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_step(sim, 3), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

static void failing_step(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim;
    double pos[3] = {1.0, 1.0, 0.0}, vel[3] = {1e300, 0.0, 0.0};
    uint8_t kind = 0;
    meniscus_kind k = {1.0, 0.0, 1};
    meniscus_diagnostics d;

    double g[3] = {DBL_MAX, 0.0, 0.0};

    vel[0] = DBL_MAX; /* with a gravity as large, v + dt a overflows in the first step */
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_set_gravity(sim, g), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 1, pos, vel, &kind), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_step(sim, 10), MENISCUS_STATUS_STEP_FAILED);
    EXPECT_STATUS(meniscus_sim_diagnostics(sim, &d), MENISCUS_STATUS_OK);
    EXPECT(d.steps == 1 && d.particles == 1 && d.count_per_kind[0] == 1);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

static void scenarios_and_checkpoints(void) {
    const char bad[] = "dim = 2\n\xff\xfe = 1\n";
    const char good[] = "[simulation]\ndim = 2\n";
    meniscus_sim *sim = (meniscus_sim *)memory;
    meniscus_params p = small_2d();

    EXPECT_STATUS(meniscus_sim_from_scenario(NULL, 0, &sim), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT(sim == NULL);
    EXPECT_STATUS(meniscus_sim_from_scenario(bad, sizeof bad - 1, NULL),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_from_scenario(bad, sizeof bad - 1, &sim),
                  MENISCUS_STATUS_INVALID_SCENARIO);
    EXPECT_STATUS(meniscus_sim_from_scenario(good, sizeof good, &sim),
                  MENISCUS_STATUS_INVALID_SCENARIO); /* includes the NUL */
    {
        meniscus_status s = meniscus_sim_from_scenario(good, sizeof good - 1, &sim);
        EXPECT(s == MENISCUS_STATUS_UNSUPPORTED || s == MENISCUS_STATUS_INVALID_SCENARIO ||
               s == MENISCUS_STATUS_OK);
        if (s == MENISCUS_STATUS_OK) {
            meniscus_sim_free(sim);
        }
    }
    EXPECT_STATUS(meniscus_sim_load_checkpoint(NULL, &sim), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_save_checkpoint(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

static void walls_and_pressure(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim;
    double point[3] = {0.5, 0.0, 0.0}, normal[3] = {2.0, 0.0, 0.0}, zero[3] = {0, 0, 0};
    double axis[3] = {0.0, 0.0, 1.0}, centre[3] = {1.5, 1.5, 0.0};
    double pos[3] = {0.7, 1.5, 0.0}, vel[3] = {-1.0, 0.0, 0.0}, eos = 0, virial = 0;
    meniscus_wall_motion backwards = {0.1, 1.0, 0.5};
    meniscus_kind k = {1.0, 0.0, 1};
    uint8_t kind = 0;
    size_t count = 0;
    int i;

    p.periodic[0] = 0;
    p.dt = 0.01;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_plane(sim, NULL, normal, NULL),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_plane(sim, point, zero, NULL),
                  MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_plane(sim, point, normal, &backwards),
                  MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_cylinder(sim, centre, axis, -1.0, 1, NULL),
                  MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_no_slip_wall(sim, point, NULL),
                  MENISCUS_STATUS_NULL_PARAMETER);
    for (i = 0; i < 8; i++) {
        EXPECT_STATUS(meniscus_sim_add_plane(sim, point, normal, NULL), MENISCUS_STATUS_OK);
    }
    EXPECT_STATUS(meniscus_sim_add_plane(sim, point, normal, NULL), MENISCUS_STATUS_FULL);
    EXPECT_STATUS(meniscus_sim_clear_walls(sim), MENISCUS_STATUS_OK);
    /* A particle thrown at a reflecting plane comes back. */
    EXPECT_STATUS(meniscus_sim_add_plane(sim, point, normal, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_cylinder(sim, centre, axis, 1.4, 1, NULL),
                  MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 1, pos, vel, &kind), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_step(sim, 50), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_positions(sim, pos, 3), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_velocities(sim, vel, 3), MENISCUS_STATUS_OK);
    EXPECT(pos[0] > 0.5 && vel[0] > 0.0);
    EXPECT_STATUS(meniscus_sim_mechanical_pressure(sim, centre, 0.0, &eos, &virial, &count),
                  MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_mechanical_pressure(sim, NULL, 1.0, &eos, &virial, &count),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_mechanical_pressure(sim, centre, 1.4, &eos, &virial, &count),
                  MENISCUS_STATUS_OK);
    EXPECT(count == 1 && eos > 0.0 && virial == 0.0);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

/* A small scenario (the drop-2d built-in, shrunk): made, stepped, checkpointed to `dir`,
   loaded back and compared bit for bit. Builds without the host crate return UNSUPPORTED. */
static void scenario_roundtrip(const char *dir) {
    static const char text[] =
        "name = \"tiny\"\n"
        "description = \"a small square of liquid\"\n"
        "dim = 2\n"
        "[domain]\nlo = [0.0, 0.0]\nhi = [6.0, 6.0]\nperiodic = [true, true]\n"
        "[kernel]\nrange = 1.0\n"
        "[eos]\nkt = 0.08\nattraction = 0.0075\ncovolume = 0.017\n"
        "[time]\nend_time = 1.0\ndt = 0.02\n"
        "[output]\nsnapshot_every = 250\ncheckpoint_every = 2000\n"
        "[[kinds]]\nname = \"liquid\"\nviscosity = 1.0\nmobile = true\n"
        "[[interactions]]\nbetween = [\"liquid\", \"liquid\"]\nstrength = 0.003\n"
        "[[particles]]\nkind = \"liquid\"\nfill = \"lattice\"\nspacing = 0.15\n"
        "shape = { type = \"box\", lo = [2.0, 2.0], hi = [4.0, 4.0] }\n";
    static const char not_toml[] = "dim = [";
    static double a_pos[3 * 1024], b_pos[3 * 1024];
    char path[1024];
    meniscus_sim *a = NULL, *b = NULL;
    size_t n = 0, m = 0;
    meniscus_status s = meniscus_sim_from_scenario(text, sizeof text - 1, &a);

    if (s == MENISCUS_STATUS_UNSUPPORTED) {
        EXPECT_STATUS(meniscus_sim_from_scenario(not_toml, sizeof not_toml - 1, &a),
                      MENISCUS_STATUS_UNSUPPORTED);
        EXPECT_STATUS(meniscus_sim_load_checkpoint("x", &b), MENISCUS_STATUS_UNSUPPORTED);
        return;
    }
    EXPECT_STATUS(s, MENISCUS_STATUS_OK);
    if (s != MENISCUS_STATUS_OK) {
        return;
    }
    EXPECT_STATUS(meniscus_sim_from_scenario(not_toml, sizeof not_toml - 1, &b),
                  MENISCUS_STATUS_INVALID_SCENARIO);
    EXPECT(b == NULL);
    {
        /* The scenario's settings, read back; with auto_dt the provisional 0.001. */
        static char auto_text[sizeof text + 64];
        const char *fixed = strstr(text, "dt = 0.02\n");
        double dt = 0.0, h = 0.0, lo[3], hi[3], g[3] = {1, 1, 1};
        uint32_t dim = 0, periodic[3];
        meniscus_kind k;
        meniscus_diagnostics d;
        EXPECT_STATUS(meniscus_sim_dt(a, &dt), MENISCUS_STATUS_OK);
        EXPECT(dt == 0.02);
        EXPECT_STATUS(meniscus_sim_h(a, &h), MENISCUS_STATUS_OK);
        EXPECT(h == 1.0 / 3.0);
        EXPECT_STATUS(meniscus_sim_box(a, &dim, lo, hi, periodic), MENISCUS_STATUS_OK);
        EXPECT(dim == 2 && lo[0] == 0.0 && hi[0] == 6.0 && hi[1] == 6.0);
        EXPECT(periodic[0] == 1 && periodic[1] == 1);
        EXPECT_STATUS(meniscus_sim_gravity(a, g), MENISCUS_STATUS_OK);
        EXPECT(g[0] == 0.0 && g[1] == 0.0 && g[2] == 0.0);
        EXPECT_STATUS(meniscus_sim_diagnostics(a, &d), MENISCUS_STATUS_OK);
        EXPECT(d.kinds == 1);
        EXPECT_STATUS(meniscus_sim_kind(a, 0, &k), MENISCUS_STATUS_OK);
        EXPECT(k.mass == 1.0 && k.viscosity == 1.0 && k.mobile == 1);
        EXPECT_STATUS(meniscus_sim_interaction(a, 0, 0, &h), MENISCUS_STATUS_OK);
        EXPECT(h == 0.003);
        EXPECT(fixed != NULL);
        if (fixed != NULL) {
            size_t head = (size_t)(fixed - text);
            memcpy(auto_text, text, head);
            strcpy(auto_text + head, "auto_dt = { safety = 0.5, every = 10 }\n");
            strcat(auto_text, fixed + strlen("dt = 0.02\n"));
            EXPECT_STATUS(meniscus_sim_from_scenario(auto_text, strlen(auto_text), &b),
                          MENISCUS_STATUS_OK);
            EXPECT_STATUS(meniscus_sim_dt(b, &dt), MENISCUS_STATUS_OK);
            EXPECT(dt == 0.001);
            EXPECT_STATUS(meniscus_sim_free(b), MENISCUS_STATUS_OK);
            b = NULL;
        }
    }
    EXPECT_STATUS(meniscus_sim_load_checkpoint("/nonexistent/dir/x.ckpt", &b),
                  MENISCUS_STATUS_IO_ERROR);
    snprintf(path, sizeof path, "%s/tiny.ckpt", dir);
    EXPECT_STATUS(meniscus_sim_step(a, 2), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_save_checkpoint(a, path), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_load_checkpoint(path, &b), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_step(a, 3), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_step(b, 3), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_len(a, &n), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_len(b, &m), MENISCUS_STATUS_OK);
    EXPECT(n == m && n > 100 && n <= 1024);
    EXPECT_STATUS(meniscus_sim_positions(a, a_pos, sizeof a_pos / sizeof a_pos[0]),
                  MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_positions(b, b_pos, sizeof b_pos / sizeof b_pos[0]),
                  MENISCUS_STATUS_OK);
    EXPECT(memcmp(a_pos, b_pos, 3 * n * sizeof a_pos[0]) == 0);
    EXPECT_STATUS(meniscus_sim_free(a), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_free(b), MENISCUS_STATUS_OK);
}

/* The size field of meniscus_params (the 0.x ABI guard): a struct of another size is refused
   by every function that reads one, before anything else is read. */
static void params_size(void) {
    meniscus_params p = small_2d(), q;
    meniscus_sim *sim = (meniscus_sim *)&p;
    char msg[MENISCUS_MESSAGE_CAPACITY + 1];
    size_t n;

    EXPECT(p.size == sizeof(meniscus_params));
    memset(&q, 0xab, sizeof q);
    EXPECT_STATUS(meniscus_params_default(&q, sizeof q - 8), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT(q.size != sizeof q); /* untouched */
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, NULL), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "size") != NULL);
    EXPECT_STATUS(meniscus_params_default(&q, sizeof q + 8), MENISCUS_STATUS_INVALID_PARAMETER);
    p.size = 0; /* e.g. filled by hand, or with memset */
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT(sim == NULL);
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, NULL), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "params.size = 0") != NULL);
    EXPECT_STATUS(meniscus_sim_size(&p, &n), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_cells_needed(&p, &n), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_init_in(memory, sizeof memory, &p, &sim),
                  MENISCUS_STATUS_INVALID_PARAMETER);
    p.size = sizeof p + 16; /* a newer caller's struct */
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p.size = sizeof p;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

/* dt is refused beyond Morris's sound-speed limit at the smallest sound speed,
   0.25 h / sqrt(kT), and so is anything not finite or not positive. */
static void time_step_bound(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim = NULL;
    char msg[MENISCUS_MESSAGE_CAPACITY + 1];
    double limit = 0.25 * p.h / sqrt(p.eos_kt), dt = 0.0;

    p.dt = 1e300;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, NULL), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "dt = 1e300") != NULL && strstr(msg, "sqrt(kT)") != NULL);
    p.dt = limit * (1.0 + 1e-12);
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p.dt = -0.01;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p.dt = INFINITY;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_INVALID_PARAMETER);
    p.dt = limit * (1.0 - 1e-12);
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_set_dt(sim, 1e300), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_dt(sim, 2.0 * limit), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_dt(sim, &dt), MENISCUS_STATUS_OK);
    EXPECT(dt == p.dt); /* unchanged by the refusals */
    EXPECT_STATUS(meniscus_sim_set_dt(sim, 0.5 * limit), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_dt(sim, &dt), MENISCUS_STATUS_OK);
    EXPECT(dt == 0.5 * limit);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

/* What a simulation was made with, read back. */
static void getters(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim = NULL;
    meniscus_kind water = {1.5, 0.25, 1}, wall = {2.0, 0.5, 0}, got;
    double g[3] = {0.0, -0.001, 0.0}, v3[3], lo[3], hi[3], x = 0.0;
    uint32_t periodic[3], dim = 0;
    uint8_t a, b;

    p.periodic[1] = 0;
    p.box_lo[0] = -1.0;
    p.box_hi[1] = 4.5;
    p.h = 0.3;
    p.dt = 0.004;
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_dt(sim, &x), MENISCUS_STATUS_OK);
    EXPECT(x == 0.004);
    EXPECT_STATUS(meniscus_sim_h(sim, &x), MENISCUS_STATUS_OK);
    EXPECT(x == 0.3);
    EXPECT_STATUS(meniscus_sim_box(sim, &dim, lo, hi, periodic), MENISCUS_STATUS_OK);
    EXPECT(dim == 2 && lo[0] == -1.0 && lo[1] == 0.0 && hi[0] == 3.0 && hi[1] == 4.5);
    EXPECT(periodic[0] == 1 && periodic[1] == 0);
    EXPECT_STATUS(meniscus_sim_gravity(sim, v3), MENISCUS_STATUS_OK);
    EXPECT(v3[0] == 0.0 && v3[1] == 0.0 && v3[2] == 0.0);
    EXPECT_STATUS(meniscus_sim_set_gravity(sim, g), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_gravity(sim, v3), MENISCUS_STATUS_OK);
    EXPECT(memcmp(v3, g, sizeof g) == 0);
    EXPECT_STATUS(meniscus_sim_kind(sim, 0, &got), MENISCUS_STATUS_UNKNOWN_KIND);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &water, &a), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &wall, &b), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_set_interaction(sim, a, b, 0.007), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_kind(sim, b, &got), MENISCUS_STATUS_OK);
    EXPECT(got.mass == 2.0 && got.viscosity == 0.5 && got.mobile == 0);
    EXPECT_STATUS(meniscus_sim_kind(sim, a, &got), MENISCUS_STATUS_OK);
    EXPECT(got.mass == 1.5 && got.viscosity == 0.25 && got.mobile == 1);
    EXPECT_STATUS(meniscus_sim_kind(sim, 2, &got), MENISCUS_STATUS_UNKNOWN_KIND);
    EXPECT_STATUS(meniscus_sim_interaction(sim, b, a, &x), MENISCUS_STATUS_OK);
    EXPECT(x == 0.007);
    EXPECT_STATUS(meniscus_sim_interaction(sim, a, a, &x), MENISCUS_STATUS_OK);
    EXPECT(x == 0.0);
    EXPECT_STATUS(meniscus_sim_interaction(sim, a, 7, &x), MENISCUS_STATUS_UNKNOWN_KIND);
    /* Pointers before values: a NULL output wins over an unknown kind. */
    EXPECT_STATUS(meniscus_sim_kind(sim, 7, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_interaction(sim, 7, 7, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_dt(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_h(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_gravity(sim, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_box(sim, &dim, lo, NULL, periodic),
                  MENISCUS_STATUS_NULL_PARAMETER);
    /* A NULL handle is NULL_PARAMETER for every getter (and before any other check). */
    EXPECT_STATUS(meniscus_sim_dt(NULL, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_h(NULL, &x), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_box(NULL, &dim, lo, hi, periodic),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_gravity(NULL, v3), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_kind(NULL, 0, &got), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_interaction(NULL, 0, 0, &x), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

/* A handle's message belongs to its last call: a success clears it. The thread's message
   keeps the last failure. */
static void last_error_cleared(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim = NULL;
    char msg[MENISCUS_MESSAGE_CAPACITY + 1];
    size_t n = 99, count;

    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(n == 0 && msg[0] == '\0');
    EXPECT_STATUS(meniscus_sim_set_dt(sim, -1.0), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(n > 0 && strstr(msg, "dt") != NULL);
    /* Reading the message does not clear it. */
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(n > 0);
    EXPECT_STATUS(meniscus_sim_len(sim, &count), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(n == 0 && msg[0] == '\0');
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(n > 0 && strstr(msg, "dt") != NULL);
    /* A failure from a NULL or dead handle goes to the thread only. */
    EXPECT_STATUS(meniscus_sim_set_dt(sim, -2.0), MENISCUS_STATUS_INVALID_PARAMETER);
    EXPECT_STATUS(meniscus_sim_step(NULL, 1), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_last_error(NULL, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "NULL") != NULL);
    EXPECT_STATUS(meniscus_last_error(sim, msg, sizeof msg, &n), MENISCUS_STATUS_OK);
    EXPECT(strstr(msg, "dt") != NULL);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

/* Every function that takes a handle, given NULL. */
static void null_handles(void) {
    double d[3] = {0, 0, 0};
    uint8_t u8 = 0;
    uint32_t u32 = 0;
    size_t n = 0;
    meniscus_kind k = {1.0, 0.0, 1};
    meniscus_diagnostics diag;

    EXPECT_STATUS(meniscus_sim_add_kind(NULL, &k, &u8), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_interaction(NULL, 0, 0, 0.0), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_interactions(NULL, d, 1), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_particles(NULL, 1, d, d, &u8), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_remove_particles(NULL, &u8, 1, &n), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_refresh(NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_step(NULL, 0), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_gravity(NULL, d), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_dt(NULL, 0.01), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_len(NULL, &n), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_positions(NULL, d, 3), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_velocities(NULL, d, 3), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_densities(NULL, d, 3), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_pressures(NULL, d, 3), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_kinds(NULL, &u8, 1), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_ids(NULL, &u32, 1), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_diagnostics(NULL, &diag), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_plane(NULL, d, d, NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_cylinder(NULL, d, d, 1.0, 1, NULL),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_add_no_slip_wall(NULL, d, d), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_clear_walls(NULL), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_mechanical_pressure(NULL, d, 1.0, d, d + 1, &n),
                  MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_set_threads(NULL, 1), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_save_checkpoint(NULL, "x"), MENISCUS_STATUS_NULL_PARAMETER);
    EXPECT_STATUS(meniscus_sim_free(NULL), MENISCUS_STATUS_OK);
}

/* A closed axis has no wall: a particle outside the box there is kept as given (and a
   periodic axis wraps). */
static void outside_a_closed_axis(void) {
    meniscus_params p = small_2d();
    meniscus_sim *sim = NULL;
    meniscus_kind k = {1.0, 0.0, 1};
    double pos[6] = {-0.5, 1.0, 0.0, 1.0, 7.5, 0.0}, out[6];
    uint8_t kinds[2] = {0, 0};

    p.periodic[0] = 0; /* x closed, y periodic over [0, 3) */
    EXPECT_STATUS(meniscus_sim_new(&p, &sim), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_kind(sim, &k, NULL), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_add_particles(sim, 2, pos, NULL, kinds), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_positions(sim, out, 6), MENISCUS_STATUS_OK);
    EXPECT(out[0] == -0.5 && out[1] == 1.0);
    EXPECT(out[3] == 1.0 && out[4] == 1.5);
    EXPECT_STATUS(meniscus_sim_step(sim, 5), MENISCUS_STATUS_OK);
    EXPECT_STATUS(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
}

int main(int argc, char **argv) {
    versions();
    scenario_roundtrip(argc > 1 ? argv[1] : ".");
    null_pointers();
    too_small_buffers();
    capacities_and_settings();
    failing_step();
    scenarios_and_checkpoints();
    walls_and_pressure();
    params_size();
    time_step_bound();
    getters();
    last_error_cleared();
    null_handles();
    outside_a_closed_axis();
    if (failures) {
        fprintf(stderr, "%d checks failed\n", failures);
        return 1;
    }
    printf("all checks passed\n");
    return 0;
}
