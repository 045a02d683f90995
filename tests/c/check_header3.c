/* Compiled with the official FMI 3.0 headers (fmpy ships them): every declaration of
 * esaa_fmu3.h must be compatible with the standard's function type, and every function must
 * link against the FMI 3.0 esaa_plant.so. Built and run by tests/python/test_fmi3.py. */
#include <stdio.h>
#include <string.h>
#include "esaa_fmu3.h"

int main(void) {
    fmi3GetVersionTYPE *pGetVersion = fmi3GetVersion;
    fmi3SetDebugLoggingTYPE *pSetDebugLogging = fmi3SetDebugLogging;
    fmi3InstantiateModelExchangeTYPE *pInstantiateModelExchange = fmi3InstantiateModelExchange;
    fmi3InstantiateCoSimulationTYPE *pInstantiateCoSimulation = fmi3InstantiateCoSimulation;
    fmi3InstantiateScheduledExecutionTYPE *pInstantiateScheduledExecution = fmi3InstantiateScheduledExecution;
    fmi3FreeInstanceTYPE *pFreeInstance = fmi3FreeInstance;
    fmi3EnterInitializationModeTYPE *pEnterInitializationMode = fmi3EnterInitializationMode;
    fmi3ExitInitializationModeTYPE *pExitInitializationMode = fmi3ExitInitializationMode;
    fmi3EnterEventModeTYPE *pEnterEventMode = fmi3EnterEventMode;
    fmi3TerminateTYPE *pTerminate = fmi3Terminate;
    fmi3ResetTYPE *pReset = fmi3Reset;
    fmi3GetFloat32TYPE *pGetFloat32 = fmi3GetFloat32;
    fmi3GetFloat64TYPE *pGetFloat64 = fmi3GetFloat64;
    fmi3GetInt8TYPE *pGetInt8 = fmi3GetInt8;
    fmi3GetUInt8TYPE *pGetUInt8 = fmi3GetUInt8;
    fmi3GetInt16TYPE *pGetInt16 = fmi3GetInt16;
    fmi3GetUInt16TYPE *pGetUInt16 = fmi3GetUInt16;
    fmi3GetInt32TYPE *pGetInt32 = fmi3GetInt32;
    fmi3GetUInt32TYPE *pGetUInt32 = fmi3GetUInt32;
    fmi3GetInt64TYPE *pGetInt64 = fmi3GetInt64;
    fmi3GetUInt64TYPE *pGetUInt64 = fmi3GetUInt64;
    fmi3GetBooleanTYPE *pGetBoolean = fmi3GetBoolean;
    fmi3GetStringTYPE *pGetString = fmi3GetString;
    fmi3GetBinaryTYPE *pGetBinary = fmi3GetBinary;
    fmi3GetClockTYPE *pGetClock = fmi3GetClock;
    fmi3SetFloat32TYPE *pSetFloat32 = fmi3SetFloat32;
    fmi3SetFloat64TYPE *pSetFloat64 = fmi3SetFloat64;
    fmi3SetInt8TYPE *pSetInt8 = fmi3SetInt8;
    fmi3SetUInt8TYPE *pSetUInt8 = fmi3SetUInt8;
    fmi3SetInt16TYPE *pSetInt16 = fmi3SetInt16;
    fmi3SetUInt16TYPE *pSetUInt16 = fmi3SetUInt16;
    fmi3SetInt32TYPE *pSetInt32 = fmi3SetInt32;
    fmi3SetUInt32TYPE *pSetUInt32 = fmi3SetUInt32;
    fmi3SetInt64TYPE *pSetInt64 = fmi3SetInt64;
    fmi3SetUInt64TYPE *pSetUInt64 = fmi3SetUInt64;
    fmi3SetBooleanTYPE *pSetBoolean = fmi3SetBoolean;
    fmi3SetStringTYPE *pSetString = fmi3SetString;
    fmi3SetBinaryTYPE *pSetBinary = fmi3SetBinary;
    fmi3SetClockTYPE *pSetClock = fmi3SetClock;
    fmi3GetNumberOfVariableDependenciesTYPE *pGetNumberOfVariableDependencies = fmi3GetNumberOfVariableDependencies;
    fmi3GetVariableDependenciesTYPE *pGetVariableDependencies = fmi3GetVariableDependencies;
    fmi3GetFMUStateTYPE *pGetFMUState = fmi3GetFMUState;
    fmi3SetFMUStateTYPE *pSetFMUState = fmi3SetFMUState;
    fmi3FreeFMUStateTYPE *pFreeFMUState = fmi3FreeFMUState;
    fmi3SerializedFMUStateSizeTYPE *pSerializedFMUStateSize = fmi3SerializedFMUStateSize;
    fmi3SerializeFMUStateTYPE *pSerializeFMUState = fmi3SerializeFMUState;
    fmi3DeserializeFMUStateTYPE *pDeserializeFMUState = fmi3DeserializeFMUState;
    fmi3GetDirectionalDerivativeTYPE *pGetDirectionalDerivative = fmi3GetDirectionalDerivative;
    fmi3GetAdjointDerivativeTYPE *pGetAdjointDerivative = fmi3GetAdjointDerivative;
    fmi3EnterConfigurationModeTYPE *pEnterConfigurationMode = fmi3EnterConfigurationMode;
    fmi3ExitConfigurationModeTYPE *pExitConfigurationMode = fmi3ExitConfigurationMode;
    fmi3GetIntervalDecimalTYPE *pGetIntervalDecimal = fmi3GetIntervalDecimal;
    fmi3GetIntervalFractionTYPE *pGetIntervalFraction = fmi3GetIntervalFraction;
    fmi3GetShiftDecimalTYPE *pGetShiftDecimal = fmi3GetShiftDecimal;
    fmi3GetShiftFractionTYPE *pGetShiftFraction = fmi3GetShiftFraction;
    fmi3SetIntervalDecimalTYPE *pSetIntervalDecimal = fmi3SetIntervalDecimal;
    fmi3SetIntervalFractionTYPE *pSetIntervalFraction = fmi3SetIntervalFraction;
    fmi3SetShiftDecimalTYPE *pSetShiftDecimal = fmi3SetShiftDecimal;
    fmi3SetShiftFractionTYPE *pSetShiftFraction = fmi3SetShiftFraction;
    fmi3EvaluateDiscreteStatesTYPE *pEvaluateDiscreteStates = fmi3EvaluateDiscreteStates;
    fmi3UpdateDiscreteStatesTYPE *pUpdateDiscreteStates = fmi3UpdateDiscreteStates;
    fmi3EnterContinuousTimeModeTYPE *pEnterContinuousTimeMode = fmi3EnterContinuousTimeMode;
    fmi3CompletedIntegratorStepTYPE *pCompletedIntegratorStep = fmi3CompletedIntegratorStep;
    fmi3SetTimeTYPE *pSetTime = fmi3SetTime;
    fmi3SetContinuousStatesTYPE *pSetContinuousStates = fmi3SetContinuousStates;
    fmi3GetContinuousStateDerivativesTYPE *pGetContinuousStateDerivatives = fmi3GetContinuousStateDerivatives;
    fmi3GetEventIndicatorsTYPE *pGetEventIndicators = fmi3GetEventIndicators;
    fmi3GetContinuousStatesTYPE *pGetContinuousStates = fmi3GetContinuousStates;
    fmi3GetNominalsOfContinuousStatesTYPE *pGetNominalsOfContinuousStates = fmi3GetNominalsOfContinuousStates;
    fmi3GetNumberOfEventIndicatorsTYPE *pGetNumberOfEventIndicators = fmi3GetNumberOfEventIndicators;
    fmi3GetNumberOfContinuousStatesTYPE *pGetNumberOfContinuousStates = fmi3GetNumberOfContinuousStates;
    fmi3EnterStepModeTYPE *pEnterStepMode = fmi3EnterStepMode;
    fmi3GetOutputDerivativesTYPE *pGetOutputDerivatives = fmi3GetOutputDerivatives;
    fmi3DoStepTYPE *pDoStep = fmi3DoStep;
    fmi3ActivateModelPartitionTYPE *pActivateModelPartition = fmi3ActivateModelPartition;
    const void *all[] = {(const void *)pGetVersion, (const void *)pSetDebugLogging, (const void *)pInstantiateModelExchange, (const void *)pInstantiateCoSimulation, (const void *)pInstantiateScheduledExecution, (const void *)pFreeInstance, (const void *)pEnterInitializationMode, (const void *)pExitInitializationMode, (const void *)pEnterEventMode, (const void *)pTerminate, (const void *)pReset, (const void *)pGetFloat32, (const void *)pGetFloat64, (const void *)pGetInt8, (const void *)pGetUInt8, (const void *)pGetInt16, (const void *)pGetUInt16, (const void *)pGetInt32, (const void *)pGetUInt32, (const void *)pGetInt64, (const void *)pGetUInt64, (const void *)pGetBoolean, (const void *)pGetString, (const void *)pGetBinary, (const void *)pGetClock, (const void *)pSetFloat32, (const void *)pSetFloat64, (const void *)pSetInt8, (const void *)pSetUInt8, (const void *)pSetInt16, (const void *)pSetUInt16, (const void *)pSetInt32, (const void *)pSetUInt32, (const void *)pSetInt64, (const void *)pSetUInt64, (const void *)pSetBoolean, (const void *)pSetString, (const void *)pSetBinary, (const void *)pSetClock, (const void *)pGetNumberOfVariableDependencies, (const void *)pGetVariableDependencies, (const void *)pGetFMUState, (const void *)pSetFMUState, (const void *)pFreeFMUState, (const void *)pSerializedFMUStateSize, (const void *)pSerializeFMUState, (const void *)pDeserializeFMUState, (const void *)pGetDirectionalDerivative, (const void *)pGetAdjointDerivative, (const void *)pEnterConfigurationMode, (const void *)pExitConfigurationMode, (const void *)pGetIntervalDecimal, (const void *)pGetIntervalFraction, (const void *)pGetShiftDecimal, (const void *)pGetShiftFraction, (const void *)pSetIntervalDecimal, (const void *)pSetIntervalFraction, (const void *)pSetShiftDecimal, (const void *)pSetShiftFraction, (const void *)pEvaluateDiscreteStates, (const void *)pUpdateDiscreteStates, (const void *)pEnterContinuousTimeMode, (const void *)pCompletedIntegratorStep, (const void *)pSetTime, (const void *)pSetContinuousStates, (const void *)pGetContinuousStateDerivatives, (const void *)pGetEventIndicators, (const void *)pGetContinuousStates, (const void *)pGetNominalsOfContinuousStates, (const void *)pGetNumberOfEventIndicators, (const void *)pGetNumberOfContinuousStates, (const void *)pEnterStepMode, (const void *)pGetOutputDerivatives, (const void *)pDoStep, (const void *)pActivateModelPartition};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) {
        if (!all[i]) return 1;
    }
    printf("%s %zu functions\n", fmi3GetVersion(), sizeof all / sizeof all[0]);
    return strcmp(fmi3GetVersion(), "3.0") != 0;
}
