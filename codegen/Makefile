# C side of symfd: generate the C libraries, build them strictly, run their C tests.
PYTHON ?= ../.venv/bin/python

test:
	$(PYTHON) harness.py

clean:
	rm -rf build

.PHONY: test clean
