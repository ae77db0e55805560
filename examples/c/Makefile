# Builds the C examples against the meniscus staticlib:  make -C examples/c
# (then ./examples/c/drop, ./examples/c/embedded). The header is include/meniscus.h.
ROOT := ../..
CARGO ?= cargo
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic
LIB := $(ROOT)/target/release/libmeniscus_ffi.a
# What the staticlib needs from the system (cargo rustc -p meniscus-ffi -- --print native-static-libs).
LIBS := -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc

all: drop embedded

$(LIB): FORCE
	cd $(ROOT) && $(CARGO) build -p meniscus-ffi --release

drop embedded: %: %.c $(LIB) $(ROOT)/include/meniscus.h
	$(CC) $(CFLAGS) -I$(ROOT)/include $< $(LIB) $(LIBS) -o $@

clean:
	rm -f drop embedded

FORCE:
.PHONY: all clean FORCE
