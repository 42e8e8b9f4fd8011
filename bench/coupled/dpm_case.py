#!/usr/bin/env python3
"""Turn a copy of the orificePlug2D start-up into a DPMFoam case (OpenFOAM's
own CFD-DEM, Debian package openfoam) with the particles of the bench state.

    dpm_case.py CASE T0 END POSITIONS [--threads-note]

CASE is a copy of the tutorial holding the fluid start-up in the time folder
T0 (written by pimpleFoam); it is edited in place:
* the continuous phase is called `decane`: U, k, epsilon, nut of T0 become
  U.decane, ... (DPMFoam's names), and the inlet and outlet conditions look
  up phi.decane, U.decane, k.decane;
* front and back become a cyclic pair instead of `empty` (system/blockMeshDict;
  run blockMesh afterwards): on an empty pair DPMFoam puts every particle on
  the mid-plane, and the 3 layers of the slab would collapse into one;
* constant/kinematicCloudProperties: the particles of POSITIONS injected all
  at once at T0 (manualInjection, at rest), Schiller-Naumann drag
  (sphereDrag), gravity and the pressure gradient, and pairCollision with
  pairSpringSliderDashpot and wallSpringSliderDashpot: Hertz (b 1.5), the
  tutorial's elastic constants and friction, cohesion by overlap area;
* system/: DPMFoam's schemes and solvers, endTime END, one write at the end.
"""
import math
import os
import re
import sys

case, t0, end, positions = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
phase = "decane"
HEADER = "FoamFile {{ version 2.0; format ascii; class dictionary; object {}; }}\n"


def write(rel, text, obj=None):
    path = os.path.join(case, rel)
    with open(path, "w") as f:
        f.write(HEADER.format(obj or os.path.basename(rel)) + text)


# --- mesh: front and back as a cyclic pair ---------------------------------
bmd = os.path.join(case, "system", "blockMeshDict")
text = open(bmd).read()
m = re.search(r"frontAndBack\s*\{\s*type\s+empty;\s*faces\s*\((.*?)\);\s*\}", text, re.S)
if not m:
    sys.exit("dpm_case.py: no frontAndBack (empty) patch in system/blockMeshDict")
faces = re.findall(r"\(\s*\d+\s+\d+\s+\d+\s+\d+\s*\)", m.group(1))
half = len(faces) // 2          # the tutorial lists the z = 0 faces first
cyclic = (
    "front\n    {\n        type cyclic;\n        neighbourPatch back;\n        faces (" + " ".join(faces[:half]) + ");\n    }\n"
    "    back\n    {\n        type cyclic;\n        neighbourPatch front;\n        faces (" + " ".join(faces[half:]) + ");\n    }"
)
open(bmd, "w").write(text[: m.start()] + cyclic + text[m.end():])

# --- fields of T0 -----------------------------------------------------------
tdir = os.path.join(case, t0)
for name in ("U", "k", "epsilon", "nut", "p"):
    path = os.path.join(tdir, name)
    text = open(path).read()
    text = re.sub(r"frontAndBack\s*\{[^}]*\}", '"(front|back)"\n    {\n        type            cyclic;\n    }', text)

    def rename(block):
        body = re.sub(r"\n\s*(phi|U|k)\s+\w+;", "", block.group(2))
        body = re.sub(r"(\n\s*type\s+\w+;)", r"\1\n        phi phi.%s;\n        U U.%s;\n        k k.%s;" % (phase, phase, phase), body, count=1)
        return block.group(1) + body

    text = re.sub(r"(\n    (?:inlet|outlet)\n    \{)(.*?\n    \})", rename, text, flags=re.S)
    new = name if name == "p" else f"{name}.{phase}"
    text = re.sub(r"(object\s+)\w+;", r"\g<1>%s;" % new, text, count=1)
    open(os.path.join(tdir, new), "w").write(text)
    if new != name:
        os.remove(path)
for f in ("phi",):
    if os.path.exists(os.path.join(tdir, f)):
        os.remove(os.path.join(tdir, f))

# --- constant/ --------------------------------------------------------------
for f in ("demProperties", "turbulenceProperties"):
    p = os.path.join(case, "constant", f)
    if os.path.exists(p):
        os.remove(p)
write("constant/transportProperties", f"""
continuousPhase {phase};
rho.{phase}     747;            // decane, as the tutorial
transportModel  Newtonian;
nu              1.6734e-06;
""")
write(f"constant/turbulenceProperties.{phase}", """
simulationType  RAS;
RAS { RASModel kEpsilon; turbulence on; printCoeffs off; }
""", "turbulenceProperties")

# The cohesion of pairSpringSliderDashpot is an energy density times the
# overlap area, zero at zero overlap; the tutorial's is the constant force
# F_C = 1.5 pi gamma r (gamma 0.541 J/m2). Matched at the Hertz equilibrium
# overlap of a pair, as bench/liggghts/README.md does for LIGGGHTS' sjkr:
# k pi R delta = F_C at 4/3 E* sqrt(R*) delta^1.5 = F_C.
r = 2e-4
e_star = 0.5 * 1e5 / (1 - 0.36 ** 2)
f_c = 1.5 * math.pi * 0.541 * r
delta = (f_c / (4.0 / 3.0 * e_star * math.sqrt(0.5 * r))) ** (2.0 / 3.0)
ced = f_c / (math.pi * r * delta)
write("constant/kinematicCloudProperties", f"""
// bench/coupled: the particles of the bench state in OpenFOAM's own DEM.
solution
{{
    active          true;
    coupled         true;
    transient       yes;
    cellValueSourceCorrection off;
    interpolationSchemes {{ rho.{phase} cell; U.{phase} cellPoint; mu.{phase} cell; DUcDt cell; }}
    integrationSchemes {{ U Euler; }}
    sourceTerms {{ schemes {{ U semiImplicit 1; }} }}
}}

constantProperties
{{
    parcelTypeId    1;
    rhoMin          1e-15;
    minParcelMass   1e-15;
    rho0            916;            // ice
    youngsModulus   1e5;
    poissonsRatio   0.36;
    constantVolume  false;
    alphaMax        0.7;            // void fraction >= 0.3, as coupling/alphaMin
}}

subModels
{{
    particleForces
    {{
        sphereDrag;                 // Schiller-Naumann
        gravity;
        pressureGradient {{ U U.{phase}; }}
    }}

    injectionModels
    {{
        state
        {{
            type            manualInjection;
            massTotal       0;
            parcelBasisType fixed;
            nParticle       1;
            SOI             {t0};
            positionsFile   "kinematicCloudPositions";
            U0              (0 0 0);
            sizeDistribution {{ type fixedValue; fixedValueDistribution {{ value 4e-4; }} }}
        }}
    }}

    dispersionModel none;
    patchInteractionModel localInteraction;
    localInteractionCoeffs
    {{
        patches
        (
            walls  {{ type rebound; e 0.8; mu 0.1; }}
            inlet  {{ type escape; }}
            outlet {{ type escape; }}
        );
    }}
    heatTransferModel none;
    surfaceFilmModel none;
    stochasticCollisionModel none;
    radiation off;

    collisionModel pairCollision;
    pairCollisionCoeffs
    {{
        maxInteractionDistance  4e-4;   // the particle diameter
        writeReferredParticleCloud no;
        pairModel pairSpringSliderDashpot;
        pairSpringSliderDashpotCoeffs
        {{
            useEquivalentSize   no;
            alpha               0.12;   // Tsuji's damping coefficient (not calibrated to e 0.8)
            b                   1.5;    // Hertz
            mu                  0.1;    // friction, as the tutorial
            cohesionEnergyDensity {ced:.4g}; // [J/m3] matched to gamma 0.541 J/m2 (see bench/coupled/dpm_case.py)
            collisionResolutionSteps 12;
        }};
        wallModel wallSpringSliderDashpot;
        wallSpringSliderDashpotCoeffs
        {{
            useEquivalentSize   no;
            collisionResolutionSteps 12;
            youngsModulus       6.3e10; // glass, as the tutorial
            poissonsRatio       0.23;
            alpha               0.12;
            b                   1.5;
            mu                  0.1;
            cohesionEnergyDensity {ced:.4g};
        }};
        U U.{phase};
    }}
}}

cloudFunctions {{}}
""")
os.rename(positions, os.path.join(case, "constant", "kinematicCloudPositions"))

# --- system/ ----------------------------------------------------------------
write("system/controlDict", f"""
application     DPMFoam;
startFrom       startTime;
startTime       {t0};
stopAt          endTime;
endTime         {end};
deltaT          5e-4;
writeControl    timeStep;
writeInterval   100000;
purgeWrite      0;
writeFormat     ascii;
writePrecision  8;
writeCompression off;
timeFormat      general;
timePrecision   6;
runTimeModifiable false;
adjustTimeStep  no;
""")
write("system/fvSchemes", f"""
ddtSchemes {{ default Euler; }}
gradSchemes {{ default Gauss linear; grad(U.{phase}) cellLimited Gauss linear 1; }}
divSchemes
{{
    default none;
    div(alphaPhi.{phase},U.{phase}) Gauss linearUpwind grad(U.{phase});
    div(alphaPhi.{phase},k.{phase}) Gauss upwind;
    div(alphaPhi.{phase},epsilon.{phase}) Gauss upwind;
    div(((alpha.{phase}*nuEff.{phase})*dev2(T(grad(U.{phase}))))) Gauss linear;
    div(phi.{phase},k.{phase}) Gauss upwind;
    div(phi.{phase},epsilon.{phase}) Gauss upwind;
}}
laplacianSchemes {{ default Gauss linear corrected; }}
interpolationSchemes {{ default linear; }}
snGradSchemes {{ default corrected; }}
wallDist {{ method meshWave; }}
""")
write("system/fvSolution", """
solvers
{
    p { solver GAMG; smoother GaussSeidel; tolerance 1e-06; relTol 0.01; }
    pFinal { $p; relTol 0; }
    "(U|k|epsilon).*" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-06; relTol 0.1; }
    "(U|k|epsilon).*Final" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-06; relTol 0; }
}
PIMPLE { momentumPredictor yes; nOuterCorrectors 1; nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
relaxationFactors { equations { ".*" 1; } }
""")
print(f"dpm_case.py: {case}: DPMFoam from t = {t0} to {end} s, cohesionEnergyDensity {ced:.4g} J/m3")
