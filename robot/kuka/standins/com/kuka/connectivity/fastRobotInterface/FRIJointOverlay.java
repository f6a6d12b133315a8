// A stand-in, NOT KUKA's API: the least of the Sunrise class that EdaFriApplication uses, so that
// robot/kuka/check.sh can compile the application with javac and catch a typo. On a robot the
// application is built against KUKA's own libraries (robot/kuka/README.md).
package com.kuka.connectivity.fastRobotInterface;

import com.kuka.roboticsAPI.motionModel.IMotionOverlay;

public class FRIJointOverlay implements IMotionOverlay {
    public FRIJointOverlay(FRISession session, ClientCommandMode mode) {
    }
}
