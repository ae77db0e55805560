/* Links the no_std staticlib and runs it: prints the particle count after 20 steps. */
#include <stdio.h>
int meniscus_no_std_check(unsigned steps);
int main(void) {
    int n = meniscus_no_std_check(20);
    printf("no_std core: %d particles after 20 steps\n", n);
    return n == 49 ? 0 : 1;
}
