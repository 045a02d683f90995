<?xml version="1.0" encoding="utf-8"?>
<!-- The esaa plant FMU and the esaa controller FMU as one system for libcosim (OSP), n = 10.
     Beside this file: esaa_plant.fmu (esaa fmu) and esaa_controller.fmu (esaa fmu, controller flag).
     libcosim's fixed-step algorithm is Jacobi: the plant receives each command one step late
     (docs/controller-fmu.md, "Timing"). Empty endpoint: the controller runs inside its FMU; set
     it (e.g. tcp/127.0.0.1:7447) to use a controller service. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
    <StartTime>0.0</StartTime>
    <BaseStepSize>0.001</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="plant" source="esaa_plant.fmu"/>
        <Simulator name="controller" source="esaa_controller.fmu">
            <InitialValues>
                <InitialValue variable="endpoint"><String value=""/></InitialValue>
            </InitialValues>
        </Simulator>
    </Simulators>
    <Connections>
        <VariableConnection>
            <Variable simulator="plant" name="y"/>
            <Variable simulator="controller" name="y"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[1]"/>
            <Variable simulator="plant" name="u[1]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[2]"/>
            <Variable simulator="plant" name="u[2]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[3]"/>
            <Variable simulator="plant" name="u[3]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[4]"/>
            <Variable simulator="plant" name="u[4]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[5]"/>
            <Variable simulator="plant" name="u[5]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[6]"/>
            <Variable simulator="plant" name="u[6]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[7]"/>
            <Variable simulator="plant" name="u[7]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[8]"/>
            <Variable simulator="plant" name="u[8]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[9]"/>
            <Variable simulator="plant" name="u[9]"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="controller" name="u[10]"/>
            <Variable simulator="plant" name="u[10]"/>
        </VariableConnection>
    </Connections>
</OspSystemStructure>
