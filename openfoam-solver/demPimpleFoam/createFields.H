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

//- Face conductance of the pressure equation (pEqn.H): linear or harmonic
faceConductance conductance
(
    dem.properties().subOrEmptyDict("coupling"),
    voidfraction,
    voidfractionf,
    U,
    phi,
    alphaPhi,
    p
);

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

#include "createFvOptions.H"
