// A stand-in, NOT KUKA's API: the least of the Sunrise class that EdaFriApplication uses, so that
// robot/kuka/check.sh can compile the application with javac and catch a typo. On a robot the
// application is built against KUKA's own libraries (robot/kuka/README.md).
package javax.inject;

import java.lang.annotation.ElementType;
import java.lang.annotation.Retention;
import java.lang.annotation.RetentionPolicy;
import java.lang.annotation.Target;

@Retention(RetentionPolicy.RUNTIME)
@Target({ElementType.FIELD, ElementType.CONSTRUCTOR, ElementType.METHOD})
public @interface Inject {
}
