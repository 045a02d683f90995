/* Compiled with the official FMI 2.0 headers (fmpy ships them): every declaration of
 * esaa_fmu.h must be compatible with the standard's function type, and every function must
 * link against libesaa_plant.so. Built and run by tests/python/test_fmu.py. */
#include <stdio.h>
#include <string.h>
#include "esaa_fmu.h"

int main(void) {
    fmi2GetTypesPlatformTYPE *pGetTypesPlatform = fmi2GetTypesPlatform;
    fmi2GetVersionTYPE *pGetVersion = fmi2GetVersion;
    fmi2SetDebugLoggingTYPE *pSetDebugLogging = fmi2SetDebugLogging;
    fmi2InstantiateTYPE *pInstantiate = fmi2Instantiate;
    fmi2FreeInstanceTYPE *pFreeInstance = fmi2FreeInstance;
    fmi2SetupExperimentTYPE *pSetupExperiment = fmi2SetupExperiment;
    fmi2EnterInitializationModeTYPE *pEnterInitializationMode = fmi2EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *pExitInitializationMode = fmi2ExitInitializationMode;
    fmi2TerminateTYPE *pTerminate = fmi2Terminate;
    fmi2ResetTYPE *pReset = fmi2Reset;
    fmi2GetRealTYPE *pGetReal = fmi2GetReal;
    fmi2GetIntegerTYPE *pGetInteger = fmi2GetInteger;
    fmi2GetBooleanTYPE *pGetBoolean = fmi2GetBoolean;
    fmi2GetStringTYPE *pGetString = fmi2GetString;
    fmi2SetRealTYPE *pSetReal = fmi2SetReal;
    fmi2SetIntegerTYPE *pSetInteger = fmi2SetInteger;
    fmi2SetBooleanTYPE *pSetBoolean = fmi2SetBoolean;
    fmi2SetStringTYPE *pSetString = fmi2SetString;
    fmi2GetFMUstateTYPE *pGetFMUstate = fmi2GetFMUstate;
    fmi2SetFMUstateTYPE *pSetFMUstate = fmi2SetFMUstate;
    fmi2FreeFMUstateTYPE *pFreeFMUstate = fmi2FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *pSerializedFMUstateSize = fmi2SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *pSerializeFMUstate = fmi2SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *pDeSerializeFMUstate = fmi2DeSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *pGetDirectionalDerivative = fmi2GetDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *pSetRealInputDerivatives = fmi2SetRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *pGetRealOutputDerivatives = fmi2GetRealOutputDerivatives;
    fmi2DoStepTYPE *pDoStep = fmi2DoStep;
    fmi2CancelStepTYPE *pCancelStep = fmi2CancelStep;
    fmi2GetStatusTYPE *pGetStatus = fmi2GetStatus;
    fmi2GetRealStatusTYPE *pGetRealStatus = fmi2GetRealStatus;
    fmi2GetIntegerStatusTYPE *pGetIntegerStatus = fmi2GetIntegerStatus;
    fmi2GetBooleanStatusTYPE *pGetBooleanStatus = fmi2GetBooleanStatus;
    fmi2GetStringStatusTYPE *pGetStringStatus = fmi2GetStringStatus;
    const void *all[] = {(const void *)pGetTypesPlatform, (const void *)pGetVersion, (const void *)pSetDebugLogging, (const void *)pInstantiate, (const void *)pFreeInstance, (const void *)pSetupExperiment, (const void *)pEnterInitializationMode, (const void *)pExitInitializationMode, (const void *)pTerminate, (const void *)pReset, (const void *)pGetReal, (const void *)pGetInteger, (const void *)pGetBoolean, (const void *)pGetString, (const void *)pSetReal, (const void *)pSetInteger, (const void *)pSetBoolean, (const void *)pSetString, (const void *)pGetFMUstate, (const void *)pSetFMUstate, (const void *)pFreeFMUstate, (const void *)pSerializedFMUstateSize, (const void *)pSerializeFMUstate, (const void *)pDeSerializeFMUstate, (const void *)pGetDirectionalDerivative, (const void *)pSetRealInputDerivatives, (const void *)pGetRealOutputDerivatives, (const void *)pDoStep, (const void *)pCancelStep, (const void *)pGetStatus, (const void *)pGetRealStatus, (const void *)pGetIntegerStatus, (const void *)pGetBooleanStatus, (const void *)pGetStringStatus};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) {
        if (!all[i]) return 1;
    }
    printf("%s %s %zu functions\n", fmi2GetVersion(), fmi2GetTypesPlatform(), sizeof all / sizeof all[0]);
    return strcmp(fmi2GetVersion(), "2.0") != 0;
}
