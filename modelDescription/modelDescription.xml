<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Spudcan"
  guid="{49b9de66-2ba3-5100-b3b2-6f964f409a13}"
  description="Spudcan penetration into saturated soil (two-phase SPH, mudline), scene: Spudcan in medium dense sand (Case 1). Velocity or load in, penetration resistance and pore pressure out"
  author="mudline developers"
  version="0.1.0"
  license="MIT OR Apache-2.0"
  generationTool="mudline 0.1.0 fmu-build"
  variableNamingConvention="flat">
  <CoSimulation
    modelIdentifier="Spudcan"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Mode changes, scene and parameters applied at initialisation, step summaries"/>
    <Category name="logFmiCalls" description="Every FMI function call with its arguments"/>
    <Category name="logStatusWarning" description="Messages of calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages of calls that return fmi2Discard"/>
    <Category name="logStatusError" description="Messages of calls that return fmi2Error (bad arguments, bad parameters, solver failures)"/>
    <Category name="logStatusFatal" description="Messages of calls that return fmi2Fatal (internal errors)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="23" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="load_control" valueReference="1" description="false: the spudcan follows the input velocity; true: it is driven by the input load (Newton&apos;s law with spudcan_mass) (scene key bodies[spudcan].motion)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="spacing" valueReference="2" description="Initial particle spacing (scene key simulation.spacing_m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.25"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="diameter" valueReference="3" description="Spudcan diameter; the spudcan&apos;s heights and leg radius are scaled in proportion (scene key bodies[spudcan].shape.diameter_m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="spudcan_mass" valueReference="4" description="Mass of the spudcan in load control (Newton&apos;s law); a spudcan lighter than the soil it touches swings at the step scale, and a dead-weight preload is the load&apos;s mass, load / g (scene key bodies[spudcan].motion.mass_kg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="100000"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="spudcan_damping_ratio" valueReference="15" description="Damping of the spudcan in load control (Newton&apos;s law) as a fraction of critical damping 2 sqrt(E D m) of spudcan_mass against the soil&apos;s elastic stiffness youngs_modulus x diameter; start: the scene&apos;s damping over that, or 1 when the scene gives none (scene key bodies[spudcan].motion.damping_n_s_m)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" start="1"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="friction_angle" valueReference="5" description="Soil friction angle (scene key soil.friction_angle_deg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="deg" min="0" max="90" start="31.5"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="dilatancy_angle" valueReference="6" description="Soil dilatancy angle (at most the friction angle) (scene key soil.dilatancy_angle_deg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="deg" min="0" max="90" start="4.5"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="cohesion" valueReference="7" description="Soil cohesion at the soil surface (the scene&apos;s increase with depth is kept) (scene key soil.cohesion_pa)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="youngs_modulus" valueReference="8" description="Soil Young&apos;s modulus at the soil surface (the scene&apos;s increase with depth is kept) (scene key soil.youngs_modulus_pa)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" start="30000000"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="poisson_ratio" valueReference="9" description="Soil Poisson&apos;s ratio (scene key soil.poisson_ratio)" causality="parameter" variability="fixed" initial="exact">
      <Real min="-1" max="0.5" start="0.3"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="porosity" valueReference="10" description="Initial soil porosity (scene key soil.porosity)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="1" start="0.44"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="permeability" valueReference="11" description="Soil hydraulic conductivity (Darcy) (scene key soil.permeability_m_s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" min="0" max="1" start="0.00001"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="grain_density" valueReference="12" description="Density of the soil grains (scene key soil.grain_density_kg_m3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" start="2650"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="interface_friction" valueReference="13" description="Coulomb friction coefficient tan(delta) between spudcan and soil (scene key bodies[spudcan].soil_friction)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" start="0.3"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="drainage" valueReference="16" description="Drainage model of the soil: coupled (the two-phase mixture, water particles in the pores), drained (effective stress under still hydrostatic pore water) or undrained (excess pore pressure from the skeleton&apos;s volumetric strain, no relative flow); start: the scene&apos;s model (scene key soil.drainage)" causality="parameter" variability="fixed" initial="exact">
      <String start="drained"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="spudcan_damping" valueReference="14" description="Linear damping of the spudcan in load control: spudcan_damping_ratio x 2 sqrt(youngs_modulus x diameter x spudcan_mass)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N.s/m"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="velocity" valueReference="20" description="Spudcan velocity, downward positive (velocity control); held over each communication step" causality="input" variability="continuous">
      <Real unit="m/s" start="0.2"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="load" valueReference="21" description="Vertical load on the spudcan, downward positive (load control); held over each communication step" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="penetration" valueReference="30" description="Depth of the lowest point of the spudcan&apos;s widest section below the original mudline" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="penetration_over_diameter" valueReference="42" description="penetration over the spudcan&apos;s diameter, d/D" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="tip_depth" valueReference="31" description="Depth of the spudcan tip below the original mudline" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="resistance_force" valueReference="32" description="Vertical force of soil and water on the spudcan, upward positive, averaged over the last communication step (its impulse over the step divided by the step&apos;s length), so it depends on the step size; resistance_force_now is the value at the communication point" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="resistance" valueReference="33" description="resistance_force over the spudcan&apos;s plan area pi D^2/4 (averaged over the last communication step)" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="resistance_force_now" valueReference="40" description="Vertical force of soil and water on the spudcan, upward positive, at the communication point: the force of the last solver step (at most one stable_time_step before the point); penalty contact makes it spiky" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="resistance_now" valueReference="41" description="resistance_force_now over the spudcan&apos;s plan area pi D^2/4" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="pore_pressure_base" valueReference="34" description="Pore water pressure (gauge) one particle spacing below the spudcan tip: in drained and undrained soil the still water&apos;s pressure plus the soil&apos;s excess there (Shepard mean over the soil particles within the kernel support); in the coupled model the Shepard mean over the water particles there; with neither near, the still water&apos;s hydrostatic pressure. Always finite" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="excess_pore_pressure_base" valueReference="35" description="Excess (above hydrostatic) pore pressure one particle spacing below the spudcan tip (pore_pressure_base less the still water&apos;s pressure there; 0 in drained soil and where no soil or water is near)" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="max_excess_pore_pressure" valueReference="36" description="Largest excess pore pressure: over the water particles (coupled), over the soil particles (undrained; 0 when drained)" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="spudcan_velocity" valueReference="37" description="Spudcan velocity over the last solver step, downward positive" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="stable_time_step" valueReference="38" description="CFL-stable solver time step of the last evaluation (0 before the first step)" causality="output" variability="continuous" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="particle_count" valueReference="39" description="Number of soil and water particles in the domain (particles passing an open edge leave it and are removed; the log says how many)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="particles_left_domain" valueReference="43" description="Number of soil and water particles that have left the domain through an open edge since the start" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="16"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
