Info<< "Reading field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

// Interstitial (fluid) velocity flux U & Sf
#include "createPhi.H"

label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());

singlePhaseTransportModel laminarTransport(U, phi);

//- Fluid density [kg/m^3], for the forces on the particles
dimensionedScalar rho("rho", dimDensity, laminarTransport);

Info<< "Creating the DEM coupling\n" << endl;
demCoupling dem(mesh);

volScalarField& voidfraction = dem.voidfraction();
voidfraction.oldTime();

surfaceScalarField voidfractionf("voidfractionf", fvc::interpolate(voidfraction));

//- Superficial flux alpha U & Sf (what continuity conserves)
surfaceScalarField alphaPhi
(
    IOobject
    (
        "alphaPhi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    voidfractionf*phi
);
alphaPhi.oldTime();

//- Face conductance of the pressure equation (pEqn.H), coupling keyword
//  faceConductance: linear (pimpleFoam's) or harmonic (series resistances of
//  the two half cells, for packed beds; needs the Euler ddt scheme)
const word faceConductance
(
    dem.properties().subOrEmptyDict("coupling")
   .getOrDefault<word>("faceConductance", "linear")
);
if (faceConductance != "linear" && faceConductance != "harmonic")
{
    FatalErrorInFunction
        << "constant/demProperties: coupling.faceConductance '"
        << faceConductance << "' is not one of (linear harmonic)"
        << exit(FatalError);
}
const bool harmonicConductance = (faceConductance == "harmonic");
if (harmonicConductance)
{
    ITstream& ddtIs = mesh.ddtScheme("ddt(voidfraction,U)");
    const token scheme(ddtIs);
    if (!scheme.isWord() || scheme.wordToken() != "Euler")
    {
        FatalErrorInFunction
            << "system/fvSchemes: ddtSchemes gives '" << scheme
            << "' for ddt(voidfraction,U); coupling.faceConductance harmonic"
            << " supports only Euler" << exit(FatalError);
    }
}

//- The pressure gradient handed to the particles with the harmonic face
//  conductance (pEqn.H sets it, demCoupling::evolve looks it up by name): the
//  one consistent with the face fluxes. Linear: fvc::grad(p) in evolve.
autoPtr<volVectorField> gradpFaces;
if (harmonicConductance)
{
    gradpFaces.reset
    (
        new volVectorField
        (
            IOobject
            (
                "gradpFaces",
                runTime.timeName(),
                mesh,
                IOobject::NO_READ,
                IOobject::NO_WRITE
            ),
            fvc::grad(p)
        )
    );
}

Info<< "Creating the phase-weighted turbulence model\n" << endl;
autoPtr<PhaseIncompressibleTurbulenceModel<singlePhaseTransportModel>>
turbulence
(
    PhaseIncompressibleTurbulenceModel<singlePhaseTransportModel>::New
    (
        voidfraction,
        U,
        alphaPhi,
        phi,
        laminarTransport
    )
);
