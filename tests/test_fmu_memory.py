"""1,000 instantiate/free cycles (with steps, ramped inputs, FMU states and refused inputs) leak nothing
under valgrind memcheck, for FMI 2 and FMI 3. The harness is compiled here and loads
the FMU's shared library with dlopen, as an importer does."""

import shutil
import subprocess
import zipfile

import pytest

from pamarm.fmu import build_fmu

HARNESS = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#if FMI == 2
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; (void)m; }
#else
#include "fmi3Functions.h"
static void logger(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m)
{ (void)e; (void)s; (void)c; (void)m; }
#endif
#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) return 2

int main(int argc, char **argv)
{
    if (argc < 4) return 2;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) return 2;
    const char *token = argv[2];
    int cycles = atoi(argv[3]);
    unsigned input = (unsigned)atoi(argv[4]);
    double bad = NAN, good = 2.0e5;
#if FMI == 2
    LOAD(fmi2Instantiate); LOAD(fmi2FreeInstance); LOAD(fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationMode); LOAD(fmi2ExitInitializationMode); LOAD(fmi2DoStep);
    LOAD(fmi2GetFMUstate); LOAD(fmi2FreeFMUstate); LOAD(fmi2SerializedFMUstateSize);
    LOAD(fmi2SerializeFMUstate); LOAD(fmi2DeSerializeFMUstate); LOAD(fmi2SetFMUstate);
    LOAD(fmi2SetReal); LOAD(fmi2Reset); LOAD(fmi2SetRealInputDerivatives);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    for (int k = 0; k < cycles; k++) {
        fmi2Component c = fmi2Instantiate("m", k % 2 ? fmi2ModelExchange : fmi2CoSimulation,
                                          token, "", &callbacks, fmi2False, fmi2False);
        if (!c) return 3;
        if (fmi2DoStep(c, 0.0, 1e-4, fmi2True) == fmi2OK) return 4;   /* out of order */
        fmi2Reset(c);
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0);
        fmi2EnterInitializationMode(c);
        fmi2SetReal(c, &input, 1, &good);
        fmi2ExitInitializationMode(c);
        if (k % 2 == 0 && fmi2DoStep(c, 0.0, 1e-4, fmi2True) != fmi2OK) return 5;
        if (k % 2 == 0) {   /* a ramped input, then a value just off its extrapolation */
            const fmi2Integer first = 1;
            double slope = 1e5, next = good + 1e5 * 1e-4 + 1.0;
            if (fmi2SetRealInputDerivatives(c, &input, 1, &first, &slope) != fmi2OK) return 7;
            if (fmi2DoStep(c, 1e-4, 1e-4, fmi2True) != fmi2OK) return 7;
            fmi2SetReal(c, &input, 1, &next);
            if (fmi2DoStep(c, 2e-4, 1e-4, fmi2True) != fmi2OK) return 7;
        }
        fmi2FMUstate state = NULL, copy = NULL;
        size_t size = 0;
        fmi2GetFMUstate(c, &state);
        fmi2SerializedFMUstateSize(c, state, &size);
        char *bytes = malloc(size);
        fmi2SerializeFMUstate(c, state, bytes, size);
        fmi2DeSerializeFMUstate(c, bytes, size, &copy);
        fmi2SetFMUstate(c, copy);
        free(bytes);
        fmi2FreeFMUstate(c, &state);
        fmi2FreeFMUstate(c, &copy);
        if (fmi2SetReal(c, &input, 1, &bad) != fmi2Error) return 6;
        fmi2FreeInstance(c);
    }
#else
    LOAD(fmi3InstantiateCoSimulation); LOAD(fmi3InstantiateModelExchange); LOAD(fmi3FreeInstance);
    LOAD(fmi3EnterInitializationMode); LOAD(fmi3ExitInitializationMode); LOAD(fmi3DoStep);
    LOAD(fmi3GetFMUState); LOAD(fmi3FreeFMUState); LOAD(fmi3SerializedFMUStateSize);
    LOAD(fmi3SerializeFMUState); LOAD(fmi3DeserializeFMUState); LOAD(fmi3SetFMUState);
    LOAD(fmi3SetFloat64); LOAD(fmi3Reset);
    for (int k = 0; k < cycles; k++) {
        fmi3Instance c = k % 2
            ? fmi3InstantiateModelExchange("m", token, "", fmi3False, fmi3False, NULL, logger)
            : fmi3InstantiateCoSimulation("m", token, "", fmi3False, fmi3False, fmi3False,
                                          fmi3False, NULL, 0, NULL, logger, NULL);
        if (!c) return 3;
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        if (fmi3DoStep(c, 0.0, 1e-4, fmi3True, &event, &terminate, &early, &last) == fmi3OK)
            return 4;
        fmi3Reset(c);
        fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, 1.0);
        fmi3SetFloat64(c, &input, 1, &good, 1);
        fmi3ExitInitializationMode(c);
        if (k % 2 == 0 && fmi3DoStep(c, 0.0, 1e-4, fmi3True, &event, &terminate, &early, &last)
                              != fmi3OK) return 5;
        fmi3FMUState state = NULL, copy = NULL;
        size_t size = 0;
        fmi3GetFMUState(c, &state);
        fmi3SerializedFMUStateSize(c, state, &size);
        fmi3Byte *bytes = malloc(size);
        fmi3SerializeFMUState(c, state, bytes, size);
        fmi3DeserializeFMUState(c, bytes, size, &copy);
        fmi3SetFMUState(c, copy);
        free(bytes);
        fmi3FreeFMUState(c, &state);
        fmi3FreeFMUState(c, &copy);
        if (fmi3SetFloat64(c, &input, 1, &bad, 1) != fmi3Error) return 6;
        fmi3FreeInstance(c);
    }
#endif
    dlclose(lib);
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("version", [2, 3])
def test_instantiate_free_cycles_leak_nothing(tmp_path, version):
    from fmpy import read_model_description
    path = build_fmu("arm_section", version)
    description = read_model_description(str(path))
    token = description.guid if version == 2 else description.instantiationToken
    identifier = description.coSimulation.modelIdentifier
    platform = "linux64" if version == 2 else "x86_64-linux"
    with zipfile.ZipFile(path) as archive:
        archive.extractall(tmp_path)
    input_vr = next(v.valueReference for v in description.modelVariables if v.name == "p[1]")
    source = tmp_path / "harness.c"
    source.write_text(HARNESS)
    binary = tmp_path / "harness"
    subprocess.run(["gcc", "-O1", "-g", "-Wall", "-Werror", f"-DFMI={version}",
                    "-I", str(tmp_path / "sources"), str(source), "-o", str(binary), "-ldl"],
                   check=True)
    library = tmp_path / "binaries" / platform / f"{identifier}.so"
    result = subprocess.run(
        ["valgrind", "--tool=memcheck", "--leak-check=full", "--show-leak-kinds=definite,indirect,possible",
         "--errors-for-leak-kinds=definite,indirect,possible", "--error-exitcode=99",
         str(binary), str(library), token, "1000", str(input_vr)],
        capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in result.stderr
    assert "definitely lost" not in result.stderr or "definitely lost: 0 bytes" in result.stderr
