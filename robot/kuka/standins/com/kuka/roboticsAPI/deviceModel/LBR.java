// A stand-in, NOT KUKA's API: the least of the Sunrise class that EdaFriApplication uses, so that
// robot/kuka/check.sh can compile the application with javac and catch a typo. On a robot the
// application is built against KUKA's own libraries (robot/kuka/README.md).
package com.kuka.roboticsAPI.deviceModel;

import com.kuka.roboticsAPI.motionModel.IMotion;
import com.kuka.roboticsAPI.motionModel.IMotionContainer;

public abstract class LBR extends Device {
    public abstract IMotionContainer move(IMotion motion);
}
