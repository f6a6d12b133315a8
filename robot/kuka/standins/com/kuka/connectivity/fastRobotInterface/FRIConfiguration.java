// A stand-in, NOT KUKA's API: the least of the Sunrise class that EdaFriApplication uses, so that
// robot/kuka/check.sh can compile the application with javac and catch a typo. On a robot the
// application is built against KUKA's own libraries (robot/kuka/README.md).
package com.kuka.connectivity.fastRobotInterface;

import com.kuka.roboticsAPI.deviceModel.Device;

public abstract class FRIConfiguration {
    public static FRIConfiguration createRemoteConfiguration(Device device, String clientIP) {
        throw new UnsupportedOperationException("stand-in");
    }

    public abstract void setPortOnRemote(int port);

    public abstract void setSendPeriodMilliSec(int period);

    public abstract int getSendPeriodMilliSec();

    public abstract void setReceiveMultiplier(int multiplier);

    public abstract int getReceiveMultiplier();

    public abstract String getHostName();
}
