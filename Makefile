# epcontact: the two set-up commands are `make validate` (the main job) and `make test`.
# Everything runs under the `ci` profile, which inherits release: faer is unusably slow in debug.
CARGO ?= cargo
PROFILE ?= ci
BIN := target/$(PROFILE)/epcontact

.PHONY: all build test validate bench stress lint fmt clean

all: test validate

# --bins --tests: the same feature set as `cargo test`, so `make test` then `make validate`
# compiles the dependencies once.
build:
	$(CARGO) build --profile $(PROFILE) --bins --tests

test:
	$(CARGO) test --profile $(PROFILE)

validate: build
	$(BIN) validate

bench: build
	$(BIN) bench
	$(CARGO) bench --bench kernels

stress: build
	$(BIN) stress

lint:
	$(CARGO) fmt --check
	$(CARGO) clippy --all-targets --profile $(PROFILE) -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps --profile $(PROFILE)

fmt:
	$(CARGO) fmt

clean:
	$(CARGO) clean
