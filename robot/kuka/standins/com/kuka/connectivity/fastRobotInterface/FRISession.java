// A stand-in, NOT KUKA's API: the least of the Sunrise class that EdaFriApplication uses, so that
// robot/kuka/check.sh can compile the application with javac and catch a typo. On a robot the
// application is built against KUKA's own libraries (robot/kuka/README.md).
package com.kuka.connectivity.fastRobotInterface;

import java.util.concurrent.TimeUnit;
import java.util.concurrent.TimeoutException;

public class FRISession implements AutoCloseable {
    public FRISession(FRIConfiguration configuration) {
    }

    public void await(long timeout, TimeUnit unit) throws TimeoutException {
    }

    public FRIChannelInformation getFRIChannelInformation() {
        throw new UnsupportedOperationException("stand-in");
    }

    @Override
    public void close() {
    }
}
