// The header as C++: included twice, compiled with g++ -Wall -Wextra -Werror -pedantic,
// linked and run by ffi/tests/c_api.rs.
#include "meniscus.h"
#include "meniscus.h"

#include <cstdio>
#include <cstdint>
#include <cstring>
#include <vector>

int main() {
    if (std::strcmp(meniscus_version(), MENISCUS_VERSION) != 0) {
        return 1;
    }
    meniscus_params p;
    if (meniscus_params_default(&p, sizeof p) != MENISCUS_STATUS_OK) {
        return 2;
    }
    p.dim = 2;
    p.box_hi[0] = p.box_hi[1] = 3.0;
    p.particle_capacity = 2;
    std::size_t bytes = 0;
    if (meniscus_sim_size(&p, &bytes) != MENISCUS_STATUS_OK) {
        return 3;
    }
    std::vector<double> memory(bytes / sizeof(double) + 1);
    meniscus_sim *sim = nullptr;
    if (meniscus_sim_init_in(memory.data(), memory.size() * sizeof(double), &p, &sim) !=
        MENISCUS_STATUS_OK) {
        return 4;
    }
    meniscus_kind k = {1.0, 0.0, 1};
    std::uint8_t id = 0;
    const double pos[6] = {1.0, 1.0, 0.0, 1.2, 1.0, 0.0};
    const std::uint8_t kinds[2] = {0, 0};
    meniscus_status s = meniscus_sim_add_kind(sim, &k, &id);
    if (s == MENISCUS_STATUS_OK) s = meniscus_sim_add_particles(sim, 2, pos, nullptr, kinds);
    if (s == MENISCUS_STATUS_OK) s = meniscus_sim_step(sim, 5);
    meniscus_diagnostics d;
    if (s == MENISCUS_STATUS_OK) s = meniscus_sim_diagnostics(sim, &d);
    if (s != MENISCUS_STATUS_OK || d.particles != 2 || d.steps != 5) {
        return 5;
    }
    if (meniscus_sim_free(sim) != MENISCUS_STATUS_OK) {
        return 6;
    }
    std::printf("c++ ok\n");
    return 0;
}
